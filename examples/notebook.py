# %% [markdown]
# # navfield from Python: a notebook-style tour
#
# Cells are marked `# %%` (Jupyter, VS Code and Spyder run them one by one; `jupytext
# --to notebook examples/notebook.py` makes an .ipynb). Needs `pip install ./python
# matplotlib` from the repository's root, and runs from there.

# %%
import matplotlib

matplotlib.use("Agg")  # pictures to files; drop this line in a notebook
import matplotlib.pyplot as plt
import numpy as np

import navfield

world = navfield.World.from_toml("worlds/eight.toml")
print(world)
print([c["holds"] for c in world.check()])  # the paper's condition, per obstacle

# %% [markdown]
# ## Basin maps of both fields
# `labels` holds outcome codes (names in `navfield.OUTCOMES`), row 0 at the top; `extent`
# places the map for `imshow`.

# %%
fig, axes = plt.subplots(1, 2, figsize=(10, 5))
for ax, field in zip(axes, ["navigation", "corrected"]):
    m = navfield.basin(world, field=field, k=15, res=200, progress=None)
    ax.imshow(m.labels, extent=m.extent, cmap="tab10", vmin=0, vmax=9, interpolation="nearest")
    for a in m.attractors:
        ax.plot(*a["position"], "wx")
    ax.set_title(f"{field}: {100 * m.fractions['converged']:.1f}% converge")
fig.savefig("notebook-basins.png", dpi=100)

# %% [markdown]
# ## Trajectories from a few starts

# %%
starts = np.array([[0.5, 16.0], [16.0, 5.0], [-15.0, 5.0], [12.0, -9.0]])
r = navfield.simulate(world, starts, field="navigation", k=15, trajectories=True)
fig, ax = plt.subplots(figsize=(5, 5))
ax.imshow(m.labels, extent=m.extent, cmap="tab10", vmin=0, vmax=9, alpha=0.4)
for path, code in zip(r["paths"], r["outcome"]):
    ax.plot(path[:, 0], path[:, 1], label=navfield.OUTCOMES[code])
ax.legend()
fig.savefig("notebook-paths.png", dpi=100)

# %% [markdown]
# ## The field at points, and the equilibria

# %%
ev = navfield.eval(world, starts, field="navigation", k=15, jacobian=True)
print(ev.direction, ev.log_phi)
eq = navfield.equilibria(world, field="navigation", k=15)
print(eq["counts"], [e["type"] for e in eq["equilibria"]])

# %% [markdown]
# ## The paper's Monte Carlo study, in shards
# With Dask, map the shards over a cluster's workers instead of a list comprehension:
# `client.map(lambda i: navfield.sweep(shard=(i, n), **plan), range(n))`.

# %%
plan = dict(m=[2, 4, 6], k=[20, 40], trials=20, fields=["navigation", "corrected"], seed=1)
n = 3
result = navfield.merge_sweeps([navfield.sweep(shard=(i, n), **plan) for i in range(n)])
s = result.summary
for i in range(len(s["m"])):
    print(s["field"][i], s["m"][i], s["k"][i], f"{100 * s['success_ratio'][i]:.0f}%")
