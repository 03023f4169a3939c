from setuptools import find_packages, setup

package_name = "sync_bench"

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
    description="The benchmarks and the floor they are measured against (not needed to run the stack).",
    license="Apache-2.0",
)
