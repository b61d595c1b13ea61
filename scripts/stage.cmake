# Assembles the installable add-on: STAGE_DIR/ (= build/strata/) and ZIP (build/strata-<version>.zip).
# The zip holds one folder, strata/, with the manifest inside: Blender 4.2+ installs it as an
# extension ("Install from Disk"), Blender 3.4-4.1 as a legacy add-on (bl_info in __init__.py).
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
get_filename_component(stage_parent "${STAGE_DIR}" DIRECTORY)
get_filename_component(stage_name "${STAGE_DIR}" NAME)
file(REMOVE "${ZIP}")
execute_process(COMMAND "${CMAKE_COMMAND}" -E tar cf "${ZIP}" --format=zip "${stage_name}"
                WORKING_DIRECTORY "${stage_parent}" RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "could not write ${ZIP}")
endif()
