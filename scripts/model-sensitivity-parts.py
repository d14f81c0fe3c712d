# Generates docs/reproduction/parts/ms-*.json: issue 29 item 4's model-sensitivity parts.
import json, copy, sys, os
out = sys.argv[1]
FIT = {"spectrum": {"segment_length": 10000}, "fit": {"f_lo": 0.0005, "f_hi": 0.01}}
def run(seed, duration=10000, transient=1000):
    return {"duration": duration, "transient": transient, "sample_interval": 0.1, "seed": seed}
# The points (issue 29 item 4), each: base spec, its own grid axes, replicas, fetch, title.
points = {
  "ta": dict(title="T_a at (20 and 80, 20, 80)", base={"scene": {"feed": {"height": 20, "interval": 80}, "pile": {"preparation": "fed"}},
             "run": run(2901), "analysis": FIT}, grid=[{"field": "scene.table_width", "values": [20, 80]}], replicas=5, fed=True,
             what="5 series of 1e4 after 1000 per point from fed piles"),
  "klw": dict(title="klw at (160 and 20, 20, 5)", base={"scene": {"feed": {"height": 20, "interval": 5}},
             "run": run(2902, 2000, 1000), "analysis": {"spectrum": {"segment_length": 1000}, "fit": {"f_lo": 0.002, "f_hi": 0.1}}},
             grid=[{"field": "scene.table_width", "values": [20, 160]}], replicas=2, fed=False,
             fetch={"series": {"channels": "t,k_l", "every": 5}},
             what="2 runs of 2000 after 1000 per point"),
  "sm2": dict(title="SM2 and the C share at (80, 20, 2)", base={"scene": {"table_width": 80, "feed": {"interval": 2, "height": 20,
             "pauses": {"enabled": True, "cycles": 40, "k_star": 1e-06, "feed_time_min": 100, "feed_time_max": 200, "max_pause": 500}}},
             "run": run(2903, 14000, 1000), "analysis": {"avalanche": {"mode_window_T": 50, "gamma": 0.8}}},
             grid=[], replicas=8, fed=False, fetch={"mode_memory": True},
             what="8 runs of 40 stops each per point"),
  "feed": dict(title="feed cases A and B at (80, 100, 80)", base={"scene": {"table_width": 80, "feed": {"height": 100, "exclusion": 10, "interval": 80},
             "pile": {"preparation": "fed"}}, "run": run(2904), "analysis": FIT},
             grid=[{"field": "scene.feed.position", "values": ["uniform", "excluded"]}], replicas=5, fed=True,
             what="5 series of 1e4 after 1000 per point from fed piles"),
  "alpha": dict(title="alpha(w) at T = 20-80 (H = 20)", base={"scene": {"feed": {"height": 20}, "pile": {"preparation": "fed"}},
             "run": run(2905), "analysis": FIT},
             grid=[{"field": "scene.table_width", "values": [20, 40, 80]}, {"field": "scene.feed.interval", "values": [20, 40, 80]}],
             replicas=5, fed=True, what="5 series of 1e4 after 1000 per point from fed piles"),
}
# The readings: the keyword, its default first, then its alternatives (docs/model.md "The readings
# and their keywords"); the points each is run at (all but where it cannot change anything).
readings = {
  "theta": ("the 2D Theta rule", "scene.contact.tangential", ["clipped_spring", "sign_aware_freeze", "unclipped_spring"], ["ta", "klw"]),
  "uthist": ("the 2D history u_t's integration", "scene.contact.tangential", ["clipped_spring", "clipped_spring_ab2"], ["ta", "klw"]),
  # Where neither has run, the two readings of one keyword are one part: two parts would run
  # the default's children twice, bit for bit (the same keyword, value and seed).
  "tangential": ("the 2D Theta rule and the history u_t's integration", "scene.contact.tangential",
                   ["clipped_spring", "sign_aware_freeze", "unclipped_spring", "clipped_spring_ab2"], ["sm2", "feed", "alpha"]),
  "klre": ("the energy k_l and k_r sum", "observables.k_lr_energy", ["total", "translational"], ["ta", "klw", "sm2", "feed"]),
  "klrc": ("the grains k_l and k_r count", "observables.k_lr_counts", ["table", "all"], ["ta", "klw", "sm2", "feed"]),
  "removal": ("the removal depth", "scene.removal_depth", [1, 3], list(points)),
  "pilet": ("the fed pile's drop interval", "scene.pile.feed_at_run_interval", [False, True], ["ta", "feed", "alpha"]),
}
# The fed pile at T = 80 gets few drops per window: the pilet parts watch its drift over windows
# of 4000 (both values of the axis, so that only the interval differs) and feed for up to 2e5.
pairedReadings = {"klre", "klrc"}
seedOffset = {"klrc": 10}
pileOverride = {"pilet": {"drift_window": 4000, "feed_max_time": 200000}}
extra = {}
try:
    extra = json.load(open(os.path.join(os.path.dirname(__file__), "extra.json")))
except FileNotFoundError:
    pass
for k, v in extra.items():
    readings[k] = tuple(v)
for rname, (rtitle, field, values, at) in readings.items():
    for pname in at:
        p = points[pname]
        part = {"title": f"Model sensitivity (issue 29 item 4), {rtitle} ({field}: " + ", ".join(json.dumps(x) for x in values) +
                f", the default first) at {p['title']}: {p['what']}, for each value"}
        grid = copy.deepcopy(p["grid"]) + [{"field": field, "values": values}]
        if "fetch" in p:
            # Series of every child: each value's runs at each point (study_run.cpp fetches
            # those of the first "children" children, at most 16).
            part["fetch"] = copy.deepcopy(p["fetch"])
            if "series" in part["fetch"]:
                children = p["replicas"]
                for axis in grid: children *= len(axis["values"])
                assert children <= 16, f"ms-{rname}-{pname}: {children} children, over the 16 whose series are fetched"
                part["fetch"]["series"]["children"] = children
        base = copy.deepcopy(p["base"])
        # klre and klrc run with one seed per replica at every point (below): with the same base
        # seed their defaults would be the same children, so klrc's seeds are offset.
        if rname in seedOffset: base["run"]["seed"] += seedOffset[rname]
        if rname in pileOverride: base["scene"].setdefault("pile", {}).update(pileOverride[rname])
        sweep = {"base": base, "grid": grid, "replicas": p["replicas"], "executor": "local"}
        if p["fed"]: sweep["pile_seeds"] = "per_replica"
        # A reading of what is summed only: the same run seeds for both values (common random
        # numbers), one trajectory per replica except where the feed pauses end on k_l, k_r (sm2:
        # there they share their drops' random numbers and part at the first pause), so that the
        # report takes their difference replica by replica.
        if rname in pairedReadings: sweep["run_seeds"] = "per_replica"
        part["sweep"] = sweep
        with open(os.path.join(out, f"ms-{rname}-{pname}.json"), "w") as f:
            json.dump(part, f, indent=2, ensure_ascii=True)
            f.write("\n")

# Item 5: Fig. a3D the paper's way: the unbounded shear, AB2 at 4.9e-4 (below half the pair's
# limit, docs/model.md "dt guard in 3D"), a fed pile per replica, the paper's freezing, 12
# series of 1e4 per T.
for T in (2, 10, 80):
    part = {"title": f"Fig. a3D the paper's way (issue 29 item 5) at (w, H') = (30, 30), T = {T}: alpha_phi and alpha_theta from "
                     "12 series of 1e4 after 1000 with the unbounded shear (projected_spring_dashpot_unbounded, section 6) under "
                     "AB2 at dt = 4.9e-4 and the paper's freezing, from fed piles (one per replica)",
            "sweep": {"base": {"scene": {"dimension": 3, "table_width": 30, "feed": {"height": 30},
                                         "contact": {"tangential": "projected_spring_dashpot_unbounded"},
                                         "pile": {"preparation": "fed"},
                                         "effects": {"freezing": True}},
                               "run": {"integrator": "ab2", "dt": 0.00049, "duration": 10000, "transient": 1000,
                                       "sample_interval": 0.1, "seed": 2910 + T},
                               "analysis": FIT},
                      "grid": [{"field": "scene.feed.interval", "values": [T]}],
                      "replicas": 12, "executor": "local", "pile_seeds": "per_replica"}}
    with open(os.path.join(out, f"ms-a3d-paper-T{T}.json"), "w") as f:
        json.dump(part, f, indent=2, ensure_ascii=True)
        f.write("\n")
