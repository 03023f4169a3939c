from setuptools import find_packages, setup

package_name = "sync_tools"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    description="Scenarios, the launcher, the in-process reference run, bag recording, replay and reports.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "recorder = sync_tools.bag.recorder:main",
        ],
    },
)
