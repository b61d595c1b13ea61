# Assembles the installable add-on: STAGE_DIR/ (= build/strata/), then ZIP
# (build/strata-<version>-linux_x64.zip) made from it by Blender's own extension tool
# (BLENDER_EXT = bl_pkg/cli/blender_ext.py of a bpy module, run by PYTHON), which validates the
# manifest as it builds and names the zip after the platform it lists. The zip holds the add-on
# at its top level with the manifest beside __init__.py, as Install from Disk expects.
file(REMOVE_RECURSE "${STAGE_DIR}")
file(MAKE_DIRECTORY "${STAGE_DIR}" "${STAGE_DIR}/shaders")
file(COPY "${SOURCE_DIR}/addon/" DESTINATION "${STAGE_DIR}" FILES_MATCHING PATTERN "*.py"
     PATTERN "__pycache__" EXCLUDE)
file(GLOB shaders "${SOURCE_DIR}/shaders/*.glsl")
if(shaders)
  file(COPY ${shaders} DESTINATION "${STAGE_DIR}/shaders")
endif()
file(COPY "${SOURCE_DIR}/blender_manifest.toml" DESTINATION "${STAGE_DIR}")
file(COPY "${MODULE}" DESTINATION "${STAGE_DIR}")
# the libraries the module loads through its RUNPATH $ORIGIN/lib (OpenImageIO's from its wheel,
# GMP's), each under the name it is given (its SONAME), the file itself, not a link; with licences
file(MAKE_DIRECTORY "${STAGE_DIR}/lib")
foreach(library ${LIBRARIES})
  get_filename_component(name "${library}" NAME)
  get_filename_component(real "${library}" REALPATH)
  file(COPY_FILE "${real}" "${STAGE_DIR}/lib/${name}")
endforeach()
file(GLOB notices "${LIBRARY_NOTICES}/*")
file(COPY ${notices} DESTINATION "${STAGE_DIR}/lib/licenses/openimageio")

get_filename_component(zip_dir "${ZIP}" DIRECTORY)
file(GLOB stale_zips "${zip_dir}/strata-*.zip")  # earlier versions' or platforms' zips
if(stale_zips)
  file(REMOVE ${stale_zips})
endif()
# --split-platforms: one zip per platform the manifest lists, named <id>-<version>-<platform>.zip
execute_process(COMMAND "${PYTHON}" "${BLENDER_EXT}" build --source-dir "${STAGE_DIR}"
                        --output-dir "${zip_dir}" --split-platforms
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR NOT EXISTS "${ZIP}")
  message(FATAL_ERROR "blender_ext.py build did not write ${ZIP}")
endif()
execute_process(COMMAND "${PYTHON}" "${BLENDER_EXT}" validate "${ZIP}" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "blender_ext.py validate rejects ${ZIP}")
endif()
