# agents/learning/: state discretisation, actions, Q-table, policy, reward.
