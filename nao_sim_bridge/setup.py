"""ament_python package nao_sim_bridge (also pip-installable in the embedded venv)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "nao_sim_bridge"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["config/*.yaml", "model/*.xml", "model/*.yaml", "model/*.urdf",
                            "bag/msg/*/msg/*.msg"]},
    # share/<pkg>/config: the parameter files (ros2 run ... --ros-args --params-file, launch files);
    # share/<pkg>/model: the MJCF, the URDF and the parameters both are generated from.
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", sorted(glob(PACKAGE + "/config/*.yaml"))),
        ("share/" + PACKAGE + "/model", sorted(glob(PACKAGE + "/model/nao_v6*"))),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    description="MuJoCo model of the NAO V6 and the simulation bridge node (the robot of the graph), plus the MCAP recorder and player.",
    license="Apache-2.0",
    entry_points={"console_scripts": [
        "bridge = nao_sim_bridge.bridge_node:main",
        "recorder = nao_sim_bridge.recorder_node:main",
        "player = nao_sim_bridge.player_node:main",
        "build_model = nao_sim_bridge.model.build_model:main",
    ]},
)
