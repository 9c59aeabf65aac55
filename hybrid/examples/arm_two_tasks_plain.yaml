name: arm_two_tasks_plain
description: >
  arm_two_tasks switched plainly, for contrast: each mode applies its own law q' = J^-1 (-lam e) from the
  instant it is entered, so the joint rates jump at every switch (tests/test_tasks.py measures by how much).
extends: arm_two_tasks.yaml
modes:
  to_a: {task: null, outputs: {qdot: "solve(J, -lam * e_a)"}}
  to_b: {task: null, outputs: {qdot: "solve(J, -lam * e_b)"}}
