cmake_minimum_required(VERSION 3.8)
project(edt_interfaces)

# Builds three ways: colcon in a ROS 2 Jazzy workspace, plain CMake against a prefix that
# holds the ros-jazzy-* PyPI wheels, and pip (pyproject.toml, scikit-build-core).

# The rosidl typesupports are discovered through the ament index. Inside pip's isolated
# build environment nobody sets AMENT_PREFIX_PATH, so derive the prefix that holds the
# wheels from the location of the ament_package Python module (<prefix>/lib/pythonX.Y/site-packages).
if(NOT DEFINED ENV{AMENT_PREFIX_PATH} OR "$ENV{AMENT_PREFIX_PATH}" STREQUAL "")
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  execute_process(
    COMMAND "${Python3_EXECUTABLE}" -c
      "import ament_package, pathlib; print(pathlib.Path(ament_package.__file__).resolve().parents[4])"
    OUTPUT_VARIABLE _edt_wheel_prefix
    OUTPUT_STRIP_TRAILING_WHITESPACE
    RESULT_VARIABLE _edt_result)
  if(NOT _edt_result EQUAL 0)
    message(FATAL_ERROR "AMENT_PREFIX_PATH is unset and ament_package cannot be imported by "
      "${Python3_EXECUTABLE}: source a ROS 2 setup file or install ros-jazzy-ament-package.")
  endif()
  message(STATUS "AMENT_PREFIX_PATH unset: using the prefix of ament_package, ${_edt_wheel_prefix}")
  set(ENV{AMENT_PREFIX_PATH} "${_edt_wheel_prefix}")
  list(APPEND CMAKE_PREFIX_PATH "${_edt_wheel_prefix}")
endif()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TetherState.msg"
  "msg/ResistanceCommand.msg"
  "msg/ActuatorState.msg"
  "action/Maneuver.action"
  DEPENDENCIES std_msgs action_msgs
)

# The PyPI wheels export imported targets (*__rosidl_generator_py) whose include directories
# name the machine they were built on (/opt/python/...). CMake refuses non-existent include
# paths, so drop them. A regular ROS install has none, and this loop changes nothing there.
if(NOT CMAKE_VERSION VERSION_LESS 3.21)
  get_directory_property(_edt_imported_targets IMPORTED_TARGETS)
  foreach(_target IN LISTS _edt_imported_targets)
    get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT _dirs)
      continue()
    endif()
    set(_kept)
    set(_dropped FALSE)
    foreach(_dir IN LISTS _dirs)
      if(IS_ABSOLUTE "${_dir}" AND NOT _dir MATCHES "\\$<" AND NOT EXISTS "${_dir}")
        set(_dropped TRUE)
      else()
        list(APPEND _kept "${_dir}")
      endif()
    endforeach()
    if(_dropped)
      set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
    endif()
  endforeach()
endif()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
