# fit module (issue 6): Ceres fits of the angle-height law (Eq. 9), its coefficient surfaces (Eq. 10-13)
# and the joint fit; CSV / charging-HDF5 inputs; angle-law writer; refit report.
stockline_module(fit
  SOURCES src/stats.cpp src/linear_lsq.cpp src/terms.cpp src/inputs.cpp src/models.cpp src/angle_law.cpp
          src/refit.cpp src/synthetic.cpp
  DEPS stockline::core Ceres::ceres Eigen3::Eigen nlohmann_json::nlohmann_json)
