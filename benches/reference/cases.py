import numpy as np
rng = np.random.default_rng(20261213)
rows = []
for k in range(40):
    t = rng.uniform(0, 5, 6) * (rng.uniform(size=6) < 0.5)
    f = rng.normal(size=3); f *= rng.uniform(0, 0.5) / np.linalg.norm(f)
    if k < 10:
        f[:] = 0
    rows.append(list(t) + list(f) + [0, 0, 0])
for r in rows:
    print(" ".join(f"{v:.6f}" for v in r))
