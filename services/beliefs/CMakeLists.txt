find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)

# ---- wpca::belief_db: the belief store on disk (persistence.hpp) -----------
# SQLite (WAL, one transaction per frame) and the JSON export. A library of
# its own so that it is tested without a BeliefStore; it uses wpca::beliefs
# only for the one belief JSON (to_json) that every export shares.
# SQLite and nlohmann-json stay PRIVATE: persistence.hpp includes neither.
find_package(SQLite3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_library(wpca_belief_db src/persistence.cpp src/persistence_schema.cpp src/persistence_rows.cpp)
add_library(wpca::belief_db ALIAS wpca_belief_db)
target_compile_features(wpca_belief_db PUBLIC cxx_std_20)
target_include_directories(wpca_belief_db PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(wpca_belief_db
  PUBLIC wpca::core wpca::mapping Eigen3::Eigen  # mapping: StoreState::floor_map (belief.hpp)
  PRIVATE wpca::beliefs SQLite::SQLite3 nlohmann_json::nlohmann_json fmt::fmt $<BUILD_INTERFACE:wpca::warnings>)  # beliefs: to_json(Belief)
# ---- end wpca::belief_db ----------------------------------------------------
find_package(nlohmann_json 3 REQUIRED)

# The belief store (thesis §3.2, §3.6.4-§3.6.5): revision, world frame,
# combination, queries. No DDS or SQLite: their adapters link this.
add_library(wpca_beliefs src/belief.cpp src/belief_values.cpp src/store.cpp src/revise.cpp src/combine.cpp src/query.cpp src/wp.cpp src/commands.cpp src/adopt.cpp src/observe.cpp src/localize.cpp)
add_library(wpca::beliefs ALIAS wpca_beliefs)
target_compile_features(wpca_beliefs PUBLIC cxx_std_20)
target_include_directories(wpca_beliefs PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
# core for WpSet (Observation, wp_set.hpp), robot_frames for the DepthFrame
# an Observation is made from (observe.hpp), nlohmann for to_json(); the WP
# language (queries, innate beliefs, pose values) stays private.
target_link_libraries(wpca_beliefs
  PUBLIC wpca::core wpca::robot_frames wpca::mapping Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE wpca::wplang wpca::robot_pose fmt::fmt $<BUILD_INTERFACE:wpca::warnings>)
