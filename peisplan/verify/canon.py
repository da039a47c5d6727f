"""Configurations compared up to labels.

A configuration is a set of ground functionality instances and a set of
channels (Section 3.4); the labels ``f1``, ``f2`` … are only names for the
members. :class:`CanonicalConfiguration` forgets them: a member is its ground
Id and its ground postconditions (an Id may stand for instances whose
preconditions bound different values, hence different effects), a channel is
(sender Id, port, receiver Id). Two configurations are the same iff their
signatures are equal. Everything is kept as canonical s-expression text, so a
JSON configuration, a planner object and the oracle's result compare directly.

``canonical(c)`` accepts a configuration JSON object (as ``peisplan plan``
prints inside ``"configurations"``) or any object with ``functionalities``
(each with ``label``, ``name``, ``postconditions``) and ``channels`` (each with
``source``, ``target``, ``port`` or ``desc``/``dom``) and ``cost``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import InputError
from ..lang.parser import parse_term
from ..lang.terms import term_str
from .semantics import FALSE_LIKE, TRUE, effect_text


def effect_pair(key, value) -> tuple:
    """An effect as (variable text, value text); ``nil`` and ``f`` are both written ``f``."""
    if value in FALSE_LIKE:
        value = "f"
    return (term_str(key), term_str(value))


def parse_effect(text: str) -> tuple:
    """``"(in pippi = room2)"``, ``"(light r1)"`` or ``"(not (light r1))"`` as an effect pair."""
    term = parse_term(text, "<postcondition>")
    if not isinstance(term, tuple) or not term:
        raise InputError(f"not an effect: {text!r}")
    if term[0] == "not" and len(term) == 2 and isinstance(term[1], tuple):
        return effect_pair(term[1], "f")
    if len(term) >= 3 and term[-2] == "=":
        return effect_pair(term[:-2], term[-1])
    return effect_pair(term, TRUE)


def effect_pair_text(pair) -> str:
    key, value = pair
    key_t = parse_term(key)
    value_t = parse_term(value)
    return effect_text(key_t, value_t)


def _text(term) -> str:
    """Canonical text of a term given as a term or as text."""
    if isinstance(term, str) and term.startswith("("):
        return term_str(parse_term(term, "<term>"))
    if isinstance(term, str):
        return term_str(parse_term(term, "<term>"))
    return term_str(term)


@dataclass(frozen=True)
class CanonicalConfiguration:
    """A configuration up to labels, with its cost (Equation 3.2)."""

    members: frozenset  # (name text, frozenset of effect pairs)
    channels: frozenset  # (sender name, desc text, dom text, receiver name)
    cost: float | int = field(compare=False, default=0)
    details: tuple = field(compare=False, default=(), repr=False)  # per-member info, sorted by name

    @property
    def signature(self) -> tuple:
        return (self.members, self.channels)

    def __hash__(self):
        return hash(self.signature)

    def __eq__(self, other):
        return isinstance(other, CanonicalConfiguration) and self.signature == other.signature

    @property
    def names(self) -> list:
        return sorted(name for name, _ in self.members)

    @property
    def robots(self) -> list:
        return sorted({term_str(parse_term(name)[1]) for name in self.names})

    def text(self) -> str:
        """A short readable form: cost, members and channels, sorted."""
        lines = [f"cost {_num(self.cost)}: " + " ".join(self.names)]
        for src, desc, dom, dst in sorted(self.channels):
            lines.append(f"  {src} -> {dst}  {desc} {dom}")
        for name, effects in sorted(self.members):
            if effects:
                lines.append(f"  {name} sets " + " ".join(effect_pair_text(e) for e in sorted(effects)))
        return "\n".join(lines)

    def to_json(self) -> dict:
        """A configuration JSON object (labels ``f1`` … in name order), for the checker."""
        labels = {}
        functionalities = []
        by_name = {d["name"]: d for d in self.details}
        for i, (name, effects) in enumerate(sorted(self.members, key=lambda m: (m[0], sorted(m[1])))):
            labels[name] = f"f{i + 1}"
            entry = {
                "label": f"f{i + 1}",
                "name": name,
                "postconditions": [effect_pair_text(e) for e in sorted(effects)],
            }
            extra = by_name.get(name)
            if extra:
                entry.update({k: v for k, v in extra.items() if k not in entry})
            functionalities.append(entry)
        channels = [
            {"from": labels[s], "to": labels[d], "desc": desc, "dom": dom} for s, desc, dom, d in sorted(self.channels)
        ]
        return {
            "cost": _num(self.cost),
            "robots": self.robots,
            "functionalities": functionalities,
            "channels": channels,
        }


def _num(x):
    if isinstance(x, float) and x.is_integer():
        return int(x)
    return x


def _get(obj, *names, default=None):
    """The first of ``names`` a configuration has, whether it is JSON (a dict) or an object."""
    for n in names:
        if isinstance(obj, dict):
            if n in obj:
                return obj[n]
        elif hasattr(obj, n):
            return getattr(obj, n)
    return default


def canonical(config) -> CanonicalConfiguration:
    """The label-free form of a configuration given as JSON or as an object (see module doc)."""
    if isinstance(config, CanonicalConfiguration):
        return config
    functionalities = _get(config, "functionalities", default=None)
    if functionalities is None:
        raise InputError('a configuration needs "functionalities"')
    names, members = {}, []
    for f in functionalities:
        label = _get(f, "label")
        name = _text(_get(f, "name"))
        names[str(label)] = name
        post = _get(f, "postconditions", default=()) or ()
        effects = frozenset(parse_effect(p) if isinstance(p, str) else effect_pair(*p) for p in post)
        members.append((name, effects))
    channels = []
    for ch in _get(config, "channels", default=()) or ():
        src = str(_get(ch, "from", "source"))
        dst = str(_get(ch, "to", "target"))
        port = _get(ch, "port")
        if port is not None:
            desc, dom = term_str(port[0]), term_str(port[1])
        else:
            desc, dom = _text(_get(ch, "desc")), _text(_get(ch, "dom"))
        channels.append((names.get(src, "?" + src), desc, dom, names.get(dst, "?" + dst)))
    cost = _get(config, "cost", default=0)
    return CanonicalConfiguration(frozenset(members), frozenset(channels), cost)


def signatures(configs) -> list:
    """The signatures of a list of configurations, in order."""
    return [canonical(c).signature for c in configs]
