from setuptools import find_packages, setup

PACKAGE = "wires_bringup"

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
    description="Node-graph harness (lockstep, in-process or multi-process), the fly main job and the post-flight report.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'fly = wires_bringup.fly:main',
            'report = wires_bringup.report:main',
        ],
    },
)
