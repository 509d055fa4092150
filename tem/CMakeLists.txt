# PCL stays inside this library: its public headers speak models types and
# Eigen. PCL translation units are slow (4-18 s each), so PCL is included
# only by pcl_io.cc, mapping.cc, initial.cc and completion.cc.
# Open3D (Debian's libopen3d-dev 0.16) for the TSDF volume, the RGB-D
# odometry and the pose graph, included only by tsdf.cc and
# rgbd_odometry.cc, behind their headers
# (its version file wants an exact match); global, because the libraries
# and programs that link climb_tem link it too
find_package(Open3D 0.16.1 REQUIRED)
set_target_properties(Open3D::Open3D PROPERTIES IMPORTED_GLOBAL TRUE)
find_package(PCL 1.13 REQUIRED COMPONENTS common io filters features kdtree search
  sample_consensus segmentation registration surface)
add_library(climb_tem
  src/cloud_header.cc
  src/completion.cc
  src/evaluation.cc
  src/gaps.cc
  src/initial.cc
  src/shape_fit.cc
  src/linkers.cc
  src/mapping.cc
  src/outliers.cc
  src/options.cc
  src/pcl_io.cc
  src/refit.cc
  src/rgbd_odometry.cc
  src/synthetic.cc
  src/trajectory.cc
  src/tsdf.cc
)
target_include_directories(climb_tem PUBLIC include PRIVATE src)
target_include_directories(climb_tem SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(climb_tem PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(climb_tem PUBLIC climb_models Eigen3::Eigen
  PRIVATE ${PCL_LIBRARIES} Open3D::Open3D fmt::fmt)
# Eigen's umeyama (inside PCL's ICP) trips GCC 12's -Warray-bounds on a
# dynamic block of a 4x4 matrix: a false positive in third-party code
set_source_files_properties(src/mapping.cc PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)
# the neighbour distances must be PCL's kd-tree's bit for bit: no fused
# multiply-adds, whatever -march allows
set_source_files_properties(src/outliers.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
