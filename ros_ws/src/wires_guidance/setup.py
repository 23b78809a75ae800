from setuptools import find_packages, setup

PACKAGE = "wires_guidance"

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
    description="Genetic-algorithm real-time glide guidance with point-mass prediction.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'guidance_node = wires_guidance.guidance_node:main',
        ],
    },
)
