# %% [markdown]
# # navfield from Python: a notebook-style tour
#
# Cells are marked `# %%` (Jupyter, VS Code and Spyder run them one by one; `jupytext
# --to notebook examples/notebook.py` makes an .ipynb). Needs `pip install './python[plot]'`
# from the repository's root (the `plot` extra brings matplotlib), and runs from there.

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
# `labels` holds outcome codes (names in `navfield.OUTCOMES`): every spurious basin has the
# same code, `stalled`. To tell the basins apart, colour by `attractor` (0 the target, 1, 2, ...
# the spurious attractors, -1 none), with the names and shares from `attractors`. Row 0 is at
# the top; `extent` places the map for `imshow`.

# %%
NONE = (0.3, 0.3, 0.3)  # no attractor: obstacles, outside the workspace, collisions, exits


def basin_colours(m):
    """The map as an RGB image, one colour per attractor, and legend handles with each
    basin's share of the free pixels."""
    basins = [(0, "target", m.fractions["converged"])]
    basins += [
        (a["id"], "minimum at (%.1f, %.1f)" % a["position"][:2], a["fraction"]) for a in m.attractors
    ]
    rgb = np.full(m.attractor.shape + (3,), NONE)
    handles = []
    for i, name, share in basins:
        colour = plt.cm.tab10(i % 10)[:3]
        rgb[m.attractor == i] = colour
        handles.append(plt.Line2D([], [], marker="s", linestyle="", color=colour,
                                  label=f"{name}: {100 * share:.1f}%"))
    handles.append(plt.Line2D([], [], marker="s", linestyle="", color=NONE, label="no attractor"))
    return rgb, handles


maps = {}
fig, axes = plt.subplots(1, 2, figsize=(14, 5), layout="constrained")
for ax, field in zip(axes, ["navigation", "corrected"]):
    m = navfield.basin(world, field=field, k=15, res=200, progress=None)
    maps[field] = m
    rgb, handles = basin_colours(m)
    ax.imshow(rgb, extent=m.extent, interpolation="nearest")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1, 1), fontsize=8)
    ax.set_title(f"{field}, k = 15: {100 * m.fractions['converged']:.1f}% converge")
fig.savefig("notebook-basins.png", dpi=100, bbox_inches="tight")

# %% [markdown]
# ## Trajectories of the navigation field over its own basin map

# %%
starts = np.array([[0.5, 16.0], [16.0, 5.0], [-15.0, 5.0], [12.0, -9.0]])
r = navfield.simulate(world, starts, field="navigation", k=15, trajectories=True)
nav = maps["navigation"]
rgb, _ = basin_colours(nav)
fig, ax = plt.subplots(figsize=(6, 5))
ax.imshow(rgb, extent=nav.extent, interpolation="nearest", alpha=0.5)
for path, code in zip(r["paths"], r["outcome"]):
    ax.plot(path[:, 0], path[:, 1], "k-", linewidth=1)
    ax.plot(*path[0], "k.")  # the start
    end = dict(marker="o", color="white") if navfield.OUTCOMES[code] == "converged" else dict(marker="s", color="red")
    ax.plot(*path[-1], linestyle="", markeredgecolor="black", **end,
            label=f"from ({path[0, 0]:g}, {path[0, 1]:g}): {navfield.OUTCOMES[code]}")
ax.legend(title="end of each path", loc="upper left", bbox_to_anchor=(1, 1))
ax.set_title("navigation, k = 15: paths over its basins")
fig.savefig("notebook-paths.png", dpi=100, bbox_inches="tight")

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
