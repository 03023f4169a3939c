from glob import glob

from setuptools import find_packages, setup

package_name = "sync_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        # Also under share/ so ROS tools find them by package path; the plants read the package data.
        ("share/" + package_name + "/urdf", glob(package_name + "/urdf/*.urdf")),
    ],
    package_data={package_name: ["urdf/*.urdf"]},
    install_requires=["setuptools"],
    zip_safe=True,
    description="Plant models (motion axes, Pinocchio manipulators), the sim node and fault injection.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sim = sync_sim.nodes.sim:main",
        ],
    },
)
