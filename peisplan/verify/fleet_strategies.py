"""Hypothesis strategies for ecologies with fleets of interchangeable helpers (issue 15).

The configuration planner searches up to symmetry: of alternatives that differ only by devices
that are interchangeable in the state (``docs/language.md`` §10) it expands one and builds the
others lazily (:mod:`peisplan.planning.symmetry`). The ecologies of :mod:`.strategies` rarely hold
two such devices; these hold several classes of them, and devices that almost belong to one:

* the goal robot ``pippi`` runs a terminating ``work`` that needs data of one to three kinds
  (``image``, ``range``, ``sound``); ``get-KIND`` has, in a drawn order, pippi's own sensor
  (often missing or failed), **one helper** (a ``track-KIND`` on the helper passes its sensor's
  data on), a **pair** of distinct helpers whose sensors a ``fuse-KIND`` on pippi combines
  (sometimes only calibrated pairs, ``(paired ?h1 ?h2)``), a static PEIS device instead of a
  robot, and a helper the **domain names** (which fixes it: it is in no class);
* one to three **classes** of helpers: 3 to ``Scale.fleet`` (8) copies of a robot in the first,
  2 to half as many in the others (robots, or PEIS cameras), with the same instances by type, the
  same costs and resources and the same facts; instance ids private to each copy (``a3-ca``) or one
  name on all of them (``ca1``); sometimes two identical sensors on each copy (private ones then
  look alike, and the symmetry module checks the exchange fact by fact);
* **near copies**, at drawn places among the copies (so one is sometimes the first, the
  representative a wrong merge would expand): each differs from its class in one thing only --
  one cost, one resource, one fact, one instance -- so it is interchangeable with none of them;
* ``(paired …)`` facts name two copies (every ordered pair, or all but one). The symmetry module
  tells such copies apart (a copy's signature names the other copies), so there the planner
  searches without mirrors: the same checks, on the same kind of ecology;
* weights where helpers cost nothing (so many configurations tie) or much (so one helper serving
  two kinds is cheapest), counted and exclusive resources, ``max_functionalities`` bounds.

The number of configurations grows with the fleets (a pair of a class of 8 has 56 orders), so
the sizes are drawn within a budget the oracle can enumerate. Every choice shrinks towards one
class of three copies serving one kind through one helper, with nothing else.
"""

from __future__ import annotations

from hypothesis import strategies as st

from .strategies import KINDS, SMALL, Scale, _functionality, _method, _pick, _port, problem_of, track_form

GOAL_ROBOT = "pippi"
CLASS_PREFIXES = ("a", "b", "c")
ALTERNATIVES = ("helper", "pair", "local", "device", "named")
NEAR_DIFFERENCES = ("cost", "resource", "fact", "instance")


def _estimate(need, classes, local, alts) -> int:
    """An upper bound on the configurations: per kind, its alternatives' choices, multiplied."""
    total = 1
    for k in need:
        serving = {
            sort: sum(
                (c["size"] + len(c["near"])) * c["sensors"][k] for c in classes if k in c["kinds"] and c["sort"] == sort
            )
            for sort in ("r", "p")
        }
        n = 1 if local[k] else 0
        if "helper" in alts[k]:
            n += serving["r"]
        if "device" in alts[k]:
            n += serving["p"]
        if "pair" in alts[k]:
            n += serving["r"] * max(serving["r"] - 1, 0)
        if "named" in alts[k]:
            n += 1
        total *= max(n, 1)
    return total


def _fit(need, classes, local, alts, limit) -> None:
    """Keep Pi within what the oracle enumerates: drop the pair alternatives of all but the first
    kind that has one, then needed kinds but the first, then shrink the largest fleet."""
    pairs = [k for k in need if "pair" in alts[k]]
    for k in reversed(pairs[1:]):
        if _estimate(need, classes, local, alts) <= limit:
            return
        alts[k] = [a for a in alts[k] if a != "pair"]
    while len(need) > 1 and _estimate(need, classes, local, alts) > limit:
        need.pop()
    while _estimate(need, classes, local, alts) > limit:
        largest = max(classes, key=lambda c: c["size"] - (1 if c["prefix"] == "a" else 0))
        if largest["size"] <= (3 if largest["prefix"] == "a" else 2):
            return
        largest["size"] -= 1


@st.composite
def _class(draw, index: int, n_kinds: int, scale: Scale):
    """One class of interchangeable helpers: what each copy has, and how many there are."""
    kinds = sorted(draw(st.sets(st.integers(0, n_kinds - 1), min_size=1, max_size=n_kinds)))
    every = range(n_kinds)  # per-kind choices for every kind: fleet_problems may add kinds to serve
    cls = {
        "prefix": CLASS_PREFIXES[index],
        "sort": _pick(draw, [("r", 4), ("p", 1)]) if index else "r",
        "size": draw(st.integers(3, scale.fleet)) if index == 0 else draw(st.integers(2, max(2, scale.fleet // 2))),
        "kinds": kinds,
        "shared_ids": draw(st.booleans()),  # False: private ids, and no (re …) fact on them (below)
        "cost": {k: _pick(draw, [(None, 3), (0, 1), (4, 1), (1.5, 1)]) for k in every},
        "avail": {k: _pick(draw, [(None, 3), (1, 2), (2, 1), (0, 1)]) for k in every},
        "track": {k: _pick(draw, [(True, 6), (False, 1)]) for k in every},
        "sensors": {k: _pick(draw, [(1, 5), (2, 1)]) for k in every},  # identical sensors on each copy
        "sees": _pick(draw, [(True, 6), (False, 1)]),
        "charged": _pick(draw, [(True, 4), (False, 1)]),
        "cpu": _pick(draw, [(None, 2), (1, 1), (2, 1)]),
        "pairs": _pick(draw, [("all", 3), ("all-but-one", 1)]),
        # near copies: (what differs, which kind's instance, which way), each at a drawn place
        "near": {
            draw(st.integers(0, 9)): (
                draw(st.sampled_from(NEAR_DIFFERENCES)),
                draw(st.integers(0, 2)),
                draw(st.booleans()),
            )
            for _ in range(_pick(draw, [(0, 2), (1, 3), (2, 1)]))
        },
    }
    if not cls["shared_ids"]:
        # A resource fact (re TYPE DEVICE ID …) has the type as its first argument, so an id it
        # names is not private to the device (docs/language.md §10): copies with private ids and
        # such facts are in no class. Keep those for the near copies that differ in one.
        cls["avail"] = dict.fromkeys(every)
    return cls


@st.composite
def fleet_problems(draw, scale: Scale = SMALL):
    """A configuration :class:`~.strategies.Problem` whose state holds fleets of interchangeable
    helpers and near copies of them (see the module doc)."""
    features = []
    n_kinds = draw(st.integers(1, scale.kinds))
    kinds = KINDS[:n_kinds]
    need = sorted(draw(st.sets(st.integers(0, n_kinds - 1), min_size=1, max_size=n_kinds)) | {0})
    n_classes = _pick(draw, [(1, 3), (2, 2), (3, 1)])
    classes = [draw(_class(i, n_kinds, scale)) for i in range(n_classes)]
    for k in need:  # every needed kind has helpers (pippi's own sensor is often missing)
        if not any(k in c["kinds"] for c in classes):
            classes[0]["kinds"] = sorted(classes[0]["kinds"] + [k])
    alts = {}
    for k in range(n_kinds):
        chosen = [a for a in ALTERNATIVES if a == "helper" or draw(st.booleans())]
        if not any(c["sort"] == "p" for c in classes):
            chosen = [a for a in chosen if a != "device"]
        alts[k] = draw(st.permutations(chosen)) if len(chosen) > 1 else chosen
    local = {k: _pick(draw, [(None, 3), ("ok", 1), ("failed", 1)]) for k in range(n_kinds)}
    _fit(need, classes, local, alts, scale.fleet_configurations)
    for cls in classes:
        n = cls["size"] + len(cls["near"])
        near = {}
        for place, difference in cls["near"].items():
            spot = place % n
            while spot in near:
                spot = (spot + 1) % n
            near[spot] = difference
        cls["devices"] = [(f"{cls['prefix']}{i + 1}", near.get(i)) for i in range(n)]
    weights = draw(st.sampled_from([None, (0, 1), (3, 1), (10, 0)]))
    sensor_pre = _pick(draw, [(False, 3), (True, 1)])  # sensors need (charged ?r)
    resource = {k: _pick(draw, [("own", 2), (None, 1), ("cpu", 1)]) for k in range(n_kinds)}
    track_sees = _pick(draw, [(True, 3), (False, 1)])
    paired = _pick(draw, [(False, 4), (True, 1)])

    # ---------------------------------------------------------------- domain
    forms = []
    if weights is not None:
        forms.append(f"(costs :robot {weights[0]} :channel {weights[1]})")
        features.append(f"costs:{weights[0]}/{weights[1]}")
    forms.append(
        _functionality(
            "work",
            ["?r", "?id"],
            inputs=[_port(kinds[k][0], "?r") for k in need],
            postcond=["(done ?r)"],
            cost=5,
            term=True,
        )
    )
    for k, (kind, sensor, _) in enumerate(kinds):
        res = {"own": [f"(re {sensor} ?r ?id)"], "cpu": ["(re cpu ?r)"], None: []}[resource[k]]
        forms.append(
            _functionality(
                sensor,
                ["?r", "?id"],
                outputs=[_port(kind, "?r")],
                precond=["(charged ?r)"] if sensor_pre else [],
                resources=res,
                cost=3,
            )
        )
        forms.append(track_form(kind, track_sees))
        if "pair" in alts[k]:
            forms.append(
                _functionality(
                    f"fuse-{kind}",
                    ["?r", "?id", "?h1", "?h2"],
                    inputs=[_port(kind, "?h1"), _port(kind, "?h2")],
                    outputs=[_port(kind, "?r")],
                    precond=["(not (= ?h1 ?h2))"],
                    cost=1,
                )
            )
    named = {}  # kind -> the device the domain names for it
    methods = [
        {
            "name": "task",
            "params": ["?r"],
            "precond": ["((?w) (funct ?r work ?w))"],
            "channels": [(f"?g{k + 1}", "?a", _port(kinds[k][0], "?r")) for k in need],
            "body": [("?a", "(work ?r ?w)")] + [(f"?g{k + 1}", f"(get-{kinds[k][0]} ?r)") for k in need],
        }
    ]
    for k, (kind, sensor, _) in enumerate(kinds):
        out = _port(kind, "?r")
        for alt in alts[k]:
            if alt == "local":
                m = {
                    "precond": [f"((?s) (funct ?r {sensor} ?s))"],
                    "out": [("?f", out)],
                    "body": [("?f", f"({sensor} ?r ?s)")],
                }
            elif alt in ("helper", "device"):
                sort = "robot" if alt == "helper" else "peis"
                m = {
                    "precond": [f"((?h) ({sort} ?h) (not (= ?h ?r)))"],
                    "out": [("?t", out)],
                    "channels": [("?s", "?t", _port(kind, "?h"))],
                    "body": [("?t", f"(track-{kind} ?h ?tid ?r)"), ("?s", f"({sensor} ?h ?sid)")],
                }
            elif alt == "pair":
                distinct = "((?h2) (robot ?h2) (and (not (= ?h2 ?r)) (not (= ?h2 ?h1))))"
                second = "((?h2) (paired ?h1 ?h2))" if paired else distinct
                m = {
                    "precond": ["((?h1) (robot ?h1) (not (= ?h1 ?r)))", second],
                    "out": [("?f", out)],
                    "channels": [("?a", "?f", _port(kind, "?h1")), ("?b", "?f", _port(kind, "?h2"))],
                    "body": [
                        ("?f", f"(fuse-{kind} ?r ?fid ?h1 ?h2)"),
                        ("?a", f"({sensor} ?h1 ?s1)"),
                        ("?b", f"({sensor} ?h2 ?s2)"),
                    ],
                }
                if paired:
                    features.append("paired")
            else:  # named: a helper the domain names
                serving = [c for c in classes if k in c["kinds"] and c["sort"] == "r"]
                if not serving:
                    continue
                cls = serving[draw(st.integers(0, len(serving) - 1))]
                device = named[k] = cls["devices"][draw(st.integers(0, len(cls["devices"]) - 1))][0]
                m = {
                    "precond": [],
                    "out": [("?t", out)],
                    "channels": [("?s", "?t", _port(kind, device))],
                    "body": [("?t", f"(track-{kind} {device} ?tid ?r)"), ("?s", f"({sensor} {device} ?sid)")],
                }
            m.update(name=f"get-{kind}", params=["?r"])
            m.setdefault("channels", [])
            methods.append(m)
            features.append(f"{alt}:{kind}")
    forms += [_method(m) for m in methods]

    # ---------------------------------------------------------------- state
    blocks = {}  # device -> its facts
    uses = {"resource": resource, "sees": track_sees, "charged": sensor_pre}
    goal_facts = [f"(robot {GOAL_ROBOT})", f"(charged {GOAL_ROBOT})", f"(funct {GOAL_ROBOT} work wk1)"]
    for k, (kind, sensor, short) in enumerate(kinds):
        if local[k]:
            goal_facts.append(f"(funct {GOAL_ROBOT} {sensor} {short}9)")
            if local[k] == "failed":
                goal_facts.append(f"(failed {GOAL_ROBOT} {short}9)")
        if "pair" in alts[k]:
            goal_facts.append(f"(funct {GOAL_ROBOT} fuse-{kind} fu{k + 1})")
    blocks[GOAL_ROBOT] = goal_facts
    order = []  # devices in the order their facts come
    for cls in classes:
        for device, difference in cls["devices"]:
            blocks[device] = _device_facts(cls, device, difference, kinds, uses, features)
            order.append(device)
        if paired and cls["sort"] == "r":
            pairs = [(x, y) for x, _ in cls["devices"] for y, _ in cls["devices"] if x != y]
            if cls["pairs"] == "all-but-one":
                features.append("paired:all-but-one")
                pairs = pairs[1:]
            blocks[cls["devices"][0][0]] += [f"(paired {x} {y})" for x, y in pairs]
    order = list(draw(st.permutations(order)))
    goal_at = draw(st.integers(0, len(order)))
    order.insert(goal_at, GOAL_ROBOT)
    facts = [f for d in order for f in blocks[d]]
    if named:
        features.append("named:" + ",".join(sorted(set(named.values()))))
    max_f = _pick(draw, [(None, 6), (8, 1), (6, 1), (4, 1)])
    top_k = draw(st.integers(1, scale.top_k))
    sizes = "+".join(f"{c['size']}{'p' if c['sort'] == 'p' else ''}" for c in classes)
    features.append(f"fleet:{sizes}")
    return problem_of(__name__, forms, facts, GOAL_ROBOT, max_f, top_k, features)


def _ident(cls, device, short):
    """An instance id: private to the device, or one name on every copy of the class."""
    return f"{short}1" if cls["shared_ids"] else f"{device}-{short}"


def _device_facts(cls, device, difference, kinds, uses, features) -> list:
    """The facts of one copy of a class. A near copy (``difference`` = (what, which kind, which
    way)) changes exactly one thing, chosen so that the planner cannot ignore it: a cost, the
    resource its sensor takes (when the domain has one), a fact a precondition reads, an instance."""
    what, which, up = difference if difference else (None, 0, False)
    served = cls["kinds"]
    target = served[which % len(served)]  # the kind whose instance a near copy changes
    rtype = uses["resource"][target]
    if what == "resource" and rtype is None:
        what = "cost"  # the sensor takes no resource: a resource fact would change nothing
    if what == "fact" and not up and not (uses["sees"] or uses["charged"]):
        up = True  # no precondition reads sees/charged: fail an instance instead
    facts = [f"({'robot' if cls['sort'] == 'r' else 'peis'} {device})"]
    for k in served:
        kind, sensor, short = kinds[k]
        sid = _ident(cls, device, short)
        facts.append(f"(funct {device} {sensor} {sid})")
        if cls["sensors"][k] == 2:  # a twin: private twins have tied marks, so the exchange is checked
            facts.append(f"(funct {device} {sensor} {_ident(cls, device, short + '2')})")
        cost, avail = cls["cost"][k], cls["avail"][k]
        if what == "cost" and k == target:
            cost = (0 if up else 7) if cost is None else (cost + 2 if up or not cost else 0)
        if cost is not None:
            facts.append(f"(cost {device} {sid} {cost} on)")
        if what == "resource" and rtype == "own" and k == target:
            avail = 1 if avail == 0 else 0  # the only usable one, or an unusable one
        if avail is not None:
            facts.append(f"(re {sensor} {device} {sid} {avail} 2)")
        if what == "instance" and k == target and up:
            facts.append(f"(funct {device} {sensor} {_ident(cls, device, short + 'x')})")
        if cls["track"][k] != (what == "instance" and k == target and not up):
            facts.append(f"(funct {device} track-{kind} {_ident(cls, device, 't' + short)})")
    if what == "fact" and up:
        facts.append(f"(failed {device} {_ident(cls, device, kinds[target][2])})")
    toggled = None
    if what == "fact" and not up:
        toggled = "sees" if uses["sees"] and (which % 2 == 0 or not uses["charged"]) else "charged"
    if cls["sees"] != (toggled == "sees"):
        facts.append(f"(sees {device} {GOAL_ROBOT})")
    if cls["charged"] != (toggled == "charged"):
        facts.append(f"(charged {device})")
    cpu = cls["cpu"]
    if what == "resource" and rtype == "cpu":
        cpu = 0 if cpu is None else cpu - 1 if up else cpu + 1
    if cpu is not None:
        facts.append(f"(re cpu {device} {cpu} {max(cpu, 2)})")
    if what:
        features.append(f"near:{what}:{device}")
    return facts
