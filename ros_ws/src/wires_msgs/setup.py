from setuptools import find_packages, setup

PACKAGE = "wires_msgs"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    include_package_data=True,
    package_data={PACKAGE: ["data/*", "data/*/*", "data/*/*/*"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="WIRES simulator developers",
    description="Interface contract over standard ROS 2 messages, scenario schema, node base and the MCAP recorder.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'recorder_node = wires_msgs.recorder_node:main',
        ],
    },
)
