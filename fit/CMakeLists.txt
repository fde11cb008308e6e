# fit module: Ceres fits of the angle-height law (Eq. 9), its coefficient surfaces (Eq. 10-13)
# and the joint fit; CSV / charging-HDF5 inputs; angle-law writer; refit report.
stockline_module(fit
  SOURCES src/stats.cpp src/linear_lsq.cpp src/terms.cpp src/inputs.cpp src/models.cpp
          src/refit.cpp src/synthetic.cpp
  DEPS stockline::core Boost::headers Ceres::ceres Eigen3::Eigen nlohmann_json::nlohmann_json)
