"""uarrl: uncertainty-aware residual RL (Dodeja et al., RA-L 2025), a reference companion.

Modules, one concept each:
    uncertainty   distance to data (Eq. 3), ensemble variance (Eq. 4), calibrate U
    schedules     tau over time: exponential decay (Eq. 6), constant, progressive
    gating        Eq. 5: base action if U(s) < tau, else base + residual
    agent         ResidualSAC, critic on the combined action (Eqs. 8-11)
    buffer        replay of (s, a_c, a_b, r, s', a'_b, terminated)
    algorithm     Algorithm 1 as one loop, evaluation, checkpoint and resume
    evaluation    seeded episodes in worker processes, Wilson intervals, AUROC
    policies      base policies pi_b and behaviour cloning
    envs          tasks by name (uarrl.envs.make)
    demonstrations  scripted demonstration collection
    experiments   the paper's experiments assembled from the above (base policies, calibration)
"""

__version__ = "0.1.0"
