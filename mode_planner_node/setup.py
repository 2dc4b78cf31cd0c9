"""ament_python package mode_planner_node (also pip-installable in the embedded venv)."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "mode_planner_node"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["config/*.yaml", "model/*.xml", "model/*.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", sorted(glob(PACKAGE + "/config/*.yaml"))),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    description="Parallel walk/run/hop gait planner on the divergent component of motion (Honda push recovery).",
    license="Apache-2.0",
    entry_points={
        "console_scripts": ["mode_planner = mode_planner_node.node:main"],
        # the gait registry of nao_gait_nodes finds this gait here (no static import of this package)
        "nao_gait_nodes.gaits": ["mode_planner = mode_planner_node.mode_planner:ModePlanner"],
    },
)
