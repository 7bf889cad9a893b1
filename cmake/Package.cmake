# install() and the .deb (CPack). Layout under the prefix (core/Paths.h finds it from the
# executable, <prefix>/bin/bodhi -> <prefix>/share/bodhi):
#   bin/bodhi
#   share/bodhi/assets/default.glb, assets/skies/*.exr   the default scene (BODHI_ASSET_DIR)
#   share/bodhi/web/                                      the browser client (web-client/dist)
#   share/bodhi/auto_default.json, plot_quality.py        quality=auto table, bodhi quality's chart
#   share/bodhi/openapi.yaml, share/bodhi/grafana/        the API spec, the Grafana dashboard
#   lib/systemd/system/bodhi@.service                     one unit per GPU
#   share/doc/bodhi/                                      README, docs/deploy.md, the k8s manifest
# `cpack -G DEB` in the build tree packs what is already built (CMAKE_SKIP_INSTALL_ALL_DEPENDENCY:
# installing does not rebuild first); tests/package_test.sh installs it into a scratch root.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)
set(BODHI_DATA share/bodhi)

install(TARGETS bodhi RUNTIME DESTINATION bin)
install(FILES ${BODHI_ASSET_DIR}/default.glb DESTINATION ${BODHI_DATA}/assets OPTIONAL)
install(DIRECTORY ${BODHI_ASSET_DIR}/skies DESTINATION ${BODHI_DATA}/assets OPTIONAL)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/web-client/dist/ DESTINATION ${BODHI_DATA}/web OPTIONAL)
install(FILES ${CMAKE_SOURCE_DIR}/accuracy/auto_default.json ${CMAKE_SOURCE_DIR}/tools/plot_quality.py
              ${CMAKE_SOURCE_DIR}/protocol/openapi.yaml
        DESTINATION ${BODHI_DATA})
install(FILES ${CMAKE_SOURCE_DIR}/deploy/grafana/bodhi-dashboard.json DESTINATION ${BODHI_DATA}/grafana)
install(FILES ${CMAKE_SOURCE_DIR}/deploy/systemd/bodhi@.service DESTINATION lib/systemd/system)
install(FILES ${CMAKE_SOURCE_DIR}/README.md ${CMAKE_SOURCE_DIR}/docs/deploy.md
              ${CMAKE_SOURCE_DIR}/deploy/kubernetes/bodhi.yaml
        DESTINATION share/doc/bodhi)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME bodhi)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Headless GPU remote rendering server (EGL, REST + WebSocket)")
set(CPACK_PACKAGE_CONTACT "Bodhi maintainers <bodhi@localhost>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
# Depends from the binary's shared libraries (dpkg-shlibdeps); GL and EGL come from glvnd.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# Debug info stripped: the build's binary is ~130 MB with it, ~15 MB without.
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_COMPRESSION_TYPE gzip)
include(CPack)
