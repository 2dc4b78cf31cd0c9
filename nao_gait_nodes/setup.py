"""ament_python package nao_gait_nodes (also pip-installable in the embedded venv)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "nao_gait_nodes"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["config/*.yaml", "config/*.npz", "model/*.xml", "model/*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", sorted(glob(PACKAGE + "/config/*.yaml") + glob(PACKAGE + "/config/*.npz"))),
        ("share/" + PACKAGE + "/launch", sorted(glob("launch/*.launch.py"))),
        ("share/" + PACKAGE + "/foxglove", sorted(glob("foxglove/*.json"))),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    description="Gait cores (ZMP preview, 3D-LIPM, Walk2014), leg IK, stabilizer, state manager, the gait nodes, the batch runner and the scenario runner.",
    license="Apache-2.0",
    entry_points={"console_scripts": [
        "gait_node = nao_gait_nodes.nodes.gait_node:main",
        "state_manager = nao_gait_nodes.nodes.state_manager_node:main",
        "scenarios = nao_gait_nodes.evaluation.scenarios:main",
        "learn = nao_gait_nodes.learning.power:main",
    ]},
)
