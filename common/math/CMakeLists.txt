add_library(stewart_math rotation.cc)
target_include_directories(stewart_math PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stewart_math PUBLIC Eigen3::Eigen)
# Lets tests forbid heap allocation in hot paths (Eigen::internal::set_is_malloc_allowed).
target_compile_definitions(stewart_math PUBLIC EIGEN_RUNTIME_NO_MALLOC)
stewart_set_warnings(stewart_math)
