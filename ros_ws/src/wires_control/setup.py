from setuptools import find_packages, setup

PACKAGE = "wires_control"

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
    description="Hierarchical dynamic-inversion attitude control, pseudo-inputs, servo models, pitch SAS and analysis tools.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'controller_node = wires_control.controller_node:main',
            'actuators_node = wires_control.actuators_node:main',
            'analyze = wires_control.analysis.cli:main',
        ],
    },
)
