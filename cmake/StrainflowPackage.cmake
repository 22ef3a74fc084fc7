# SPDX-License-Identifier: Apache-2.0
# The Debian package, by CPack's DEB generator: `cpack -G DEB` in a build
# configured with CMAKE_INSTALL_PREFIX=/usr (scripts/package.sh). One
# package: the CLI and the conformance tool, the plugins under
# /usr/lib/<multiarch>/strainflow/plugins, the SDK (headers, static
# libraries, the CMake package), the example graphs and robot under
# /usr/share/strainflow, the docs, and the systemd service strainflow@.
# dpkg-shlibdeps computes Depends from the binaries and plugins.
set(CPACK_GENERATOR DEB)
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)  # Apache-2.0 (packaging/debian/copyright)
set(CPACK_PACKAGE_NAME strainflow)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_VENDOR "strainflow")
set(CPACK_PACKAGE_CONTACT "strainflow developers <strainflow@users.noreply.invalid>")
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${CPACK_PACKAGE_CONTACT}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "strain gages to the deflected pose of a flexible robot arm, live")
# (CPack puts the summary first: the description is the lines after it.)
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "strainflow is a multithreaded, lock-free data-acquisition pipeline: acquire,
filter, shape-integrate, rigid-body motion, transform, publish. Board
drivers and estimators are plugins; YAML graphs wire them into deployments.
Results go out over Cyclone DDS (and as ROS 2 messages), to CSV, recordings,
MCAP and HDF5. The package has the command line, the plugins, the SDK for
writing a board driver, example graphs and a systemd service per rig.")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_RELEASE 1)
# What the shared objects do not say: the service's user (adduser), and
# Python for calibrate's plot (matplotlib) and the tools.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser, procps, python3")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "python3-matplotlib")
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "https://strainflow.invalid/")
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/packaging/debian/postinst
    ${PROJECT_SOURCE_DIR}/packaging/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
include(CPack)
