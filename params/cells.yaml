# The run cells of the main job (dvc.yaml), (base policy, method, condition) each, written once: its stage `runs`
# makes one stage per key (runs@<cell>, foreach), and notebook 11 draws them; the paper grid's other cells are
# params/paper_cells.yaml (paper/dvc.yaml). tests/test_notebooks.py checks both lists against the stages and the
# figure notebooks' params. A cell runs every seed of its profile (params/05_residual_rl.yaml) and writes
# results/<profile>/runs/<cell>/.
cells:
  lift-gmm_ours-distance: {base: lift-gmm, method: ours-distance, condition: default}
  lift-gmm_rpl: {base: lift-gmm, method: rpl, condition: default}
  lift-gmm_policy-decorator: {base: lift-gmm, method: policy-decorator, condition: default}
  lift-gmm_ibrl: {base: lift-gmm, method: ibrl, condition: default}
