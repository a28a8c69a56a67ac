"""From-scratch agents: tabular (Q-learning, SARSA), REINFORCE, DQN and DDPG."""
