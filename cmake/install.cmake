# `cmake --install BUILD --prefix P` lays out an installed copy that runs from any folder:
#   P/bin/facsimile                                 the program
#   P/share/facsimile/                              data/, whole (face, AU library, FACS rules, stimuli)
#   P/share/doc/facsimile/                          README, LICENSE, docs/, third-party NOTICE and licences
#   P/share/applications/facsimile.desktop          the suite in a desktop's application menu
#   P/share/icons/hicolor/256x256/apps/facsimile.png  its icon, rendered from the face at build time
# The installed binary finds P/share/facsimile from its own folder (engine/face/data_paths.hpp).
# `make package` turns the same layout into a .deb with CPack (below).

install(TARGETS facsimile RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/data/ DESTINATION ${FACSIMILE_INSTALL_DATADIR})

install(FILES ${CMAKE_SOURCE_DIR}/README.md ${CMAKE_SOURCE_DIR}/LICENSE
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)
# Every third-party part's NOTICE and licence texts, each in a folder named after the part.
file(GLOB THIRD_PARTY_DIRS LIST_DIRECTORIES true ${CMAKE_SOURCE_DIR}/third_party/*)
foreach(part_dir ${THIRD_PARTY_DIRS})
  if(IS_DIRECTORY ${part_dir})
    get_filename_component(part ${part_dir} NAME)
    file(GLOB part_notices ${part_dir}/NOTICE* ${part_dir}/LICENSE* ${part_dir}/LICENCE*
         ${part_dir}/COPYING*)
    if(part_notices)
      install(FILES ${part_notices} DESTINATION ${CMAKE_INSTALL_DOCDIR}/third_party/${part})
    endif()
  endif()
endforeach()

install(FILES ${CMAKE_SOURCE_DIR}/packaging/facsimile.desktop
        DESTINATION ${CMAKE_INSTALL_DATADIR}/applications)

# The icon is the face itself, drawn by `facsimile render` (EGL, no display needed) whenever the
# program or the face's data change. Sanitizer builds are for testing, not installing: they
# render no icon (LeakSanitizer would fail the build on Mesa's driver leak, docs/reliability.md).
if(NOT FACSIMILE_SANITIZE)
  set(FACSIMILE_ICON ${CMAKE_BINARY_DIR}/packaging/facsimile.png)
  file(GLOB FACE_DATA CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/data/face/*)
  add_custom_command(OUTPUT ${FACSIMILE_ICON}
                     COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/packaging
                     COMMAND ${CMAKE_COMMAND} -E env --unset=FACSIMILE_DATA_DIR
                             $<TARGET_FILE:facsimile> render happiness --view three-quarter
                             --size 256x256 -o ${FACSIMILE_ICON}
                     DEPENDS facsimile ${FACE_DATA} ${CMAKE_SOURCE_DIR}/data/au_library.json
                             ${CMAKE_SOURCE_DIR}/data/expressions.json
                     COMMENT "Rendering the icon from the face (facsimile render)" VERBATIM)
  add_custom_target(facsimile_icon ALL DEPENDS ${FACSIMILE_ICON})
  install(FILES ${FACSIMILE_ICON} DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/256x256/apps)
endif()

# `make package` (cpack -G DEB in a Release build): facsimile_VERSION_ARCH.deb, installable with
# `apt-get install ./facsimile_0.1.0_amd64.deb`, which brings the runtime packages it depends on.
# dpkg-shlibdeps finds the libraries the binary links (glfw, epoxy, imgui, libstdc++, ...);
# the ones loaded at run time by name are listed here: libepoxy dlopens libEGL and libGL, and
# they load Mesa's EGL vendor and its drivers (software rendering when there is no GPU).
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME facsimile)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_DESCRIPTION "A FACS-driven face on a Waters-style muscle rig: a tool suite, \
batch rendering with no display, and a plain-text TCP stream of Action Units played on a remote face.")
set(CPACK_PACKAGE_CONTACT "facsimile developers")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
# dpkg-shlibdeps adds the runtime package of every shared library the program links, libnats's
# (libnats3.4 on bookworm) among them; the drivers it loads at run time are named here.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libegl1, libgl1, libegl-mesa0, libgl1-mesa-dri, libzmq5")
# `serve --publish` and `relay` talk to a NATS server, which may run on another machine.
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "nats-server")
include(CPack)
