"""The paper's baselines, one module per method, each run by the same runner and evaluation.

    rpl               residual RL, combined- or residual-action critic, no gate
    policy_decorator  bounded residual + progressive exploration (Yuan et al., 2024)
    ibrl              RL actor beside the base policy, proposals chosen by Q (Hu et al., 2024)
    ibrl_rpl          IBRL with a residual actor (defined in its docstring)
"""
