# OpenCV from Debian's component packages (libopencv-{core,imgproc,imgcodecs,features2d,calib3d}-dev;
# features2d: findCirclesGrid's blob detector).
# Those packages ship the headers and libraries but not OpenCVConfig.cmake (which comes only with
# the libopencv-dev metapackage and its ~250 dependencies), so this module finds them directly and
# defines civnav::opencv. civnav keeps OpenCV private to its libraries: installed headers never
# include it, so find_package(civnav) does not need it.
include_guard(GLOBAL)
find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs features2d calib3d)
if(OpenCV_FOUND)
  add_library(civnav_opencv INTERFACE)
  target_link_libraries(civnav_opencv INTERFACE ${OpenCV_LIBS})
  target_include_directories(civnav_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
else()
  find_path(CIVNAV_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
  if(NOT CIVNAV_OPENCV_INCLUDE_DIR)
    message(FATAL_ERROR "OpenCV headers not found (Debian: apt-get install libopencv-core-dev "
                        "libopencv-imgproc-dev libopencv-imgcodecs-dev libopencv-features2d-dev "
                        "libopencv-calib3d-dev)")
  endif()
  add_library(civnav_opencv INTERFACE)
  target_include_directories(civnav_opencv SYSTEM INTERFACE ${CIVNAV_OPENCV_INCLUDE_DIR})
  foreach(c core imgproc imgcodecs features2d calib3d)
    find_library(CIVNAV_OPENCV_${c} opencv_${c})
    if(NOT CIVNAV_OPENCV_${c})
      message(FATAL_ERROR "libopencv_${c} not found (Debian: apt-get install libopencv-${c}-dev)")
    endif()
    target_link_libraries(civnav_opencv INTERFACE ${CIVNAV_OPENCV_${c}})
  endforeach()
endif()
add_library(civnav::opencv ALIAS civnav_opencv)

# civnav::opencv_videoio: OpenCV's video reading (libopencv-videoio-dev), for the readers of video
# files (libs/datasets) only.
find_library(CIVNAV_OPENCV_videoio opencv_videoio)
if(NOT CIVNAV_OPENCV_videoio)
  message(FATAL_ERROR "libopencv_videoio not found (Debian: apt-get install libopencv-videoio-dev)")
endif()
add_library(civnav_opencv_videoio INTERFACE)
target_link_libraries(civnav_opencv_videoio INTERFACE civnav_opencv ${CIVNAV_OPENCV_videoio})
add_library(civnav::opencv_videoio ALIAS civnav_opencv_videoio)
