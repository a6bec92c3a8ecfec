# agents/learning/: state discretisation, actions, Q-table, epsilon-greedy, reward, the learner.
brids_library(brids_learning
  SOURCES state_space.cpp q_table.cpp reward.cpp learner.cpp
  DEPS brids_config brids_core brids_fuzzy brids_kinematics Eigen3::Eigen)

brids_test(brids_learning_unit_tests
  SOURCES state_space_test.cpp q_table_test.cpp reward_test.cpp learner_test.cpp
  DEPS brids_learning LABEL unit)
