"""The rules AdH 4.31 applies to a .bc file, written from the project's docs/adh-format.md (what
AdH accepted, refused and misread when it was run on real meshes): the oracle the tests hold
every written .bc to, independent of the writer. AdH cannot be built here."""

from __future__ import annotations

from collections import defaultdict
from typing import Dict, List, Set, Tuple

import numpy as np

STRING_CARDS = {"MTS": "material", "EGS": "edge", "NDS": "node", "MDS": "mid"}
OPENING_CARDS = ("NB", "DB", "OFF")


def parse(text: str) -> Tuple[List[List[str]], Dict[int, np.ndarray]]:
    """``(cards, series)``: the non-comment lines split into tokens, and each SERIES block's rows by id."""
    lines = [line.split("!", 1)[0].split() for line in text.splitlines()]
    lines = [tokens for tokens in lines if tokens]
    cards, series, k = [], {}, 0
    while k < len(lines):
        tokens = lines[k]
        cards.append(tokens)
        if tokens[0] == "SERIES":
            ident, count = int(tokens[2]), int(tokens[3])
            rows = np.array([[float(v) for v in row] for row in lines[k + 1:k + 1 + count]])
            assert rows.shape[0] == count, f"SERIES {ident} announces {count} rows and has {rows.shape[0]}"
            assert ident not in series, f"two SERIES with id {ident}"
            series[ident] = rows
            k += count
        k += 1
    return cards, series


def check_bc(text: str, materials: np.ndarray, triangles: np.ndarray) -> Dict[str, object]:
    """Assert every rule of adh-format.md on a .bc ``text`` for a mesh with element ``materials
    (M,)`` and 0-based counter-clockwise ``triangles (M, 3)``; returns what it found (strings by
    kind, cards, series) for further checks."""
    cards, series = parse(text)
    assert cards and cards[-1] == ["END"], "the last card is END"
    names = {" ".join(card[:2]) for card in cards} | {card[0] for card in cards}
    for required in ("OP SW2", "MTS", "MP EVS", "SERIES DT", "SERIES AWRITE", "TC TF"):
        assert required in names, f"{required} is required (without it AdH stops or does nothing)"
    kind_of: Dict[int, str] = {}
    material_string: Dict[int, int] = {}
    edges_of: Dict[int, List[Tuple[int, int]]] = defaultdict(list)
    for card in cards:
        if card[0] in STRING_CARDS:
            string = int(card[-1])
            kind = STRING_CARDS[card[0]]
            assert kind_of.setdefault(string, kind) == kind, \
                f"string {string} is used for two string types (AdH: 'String number is already used')"
            if card[0] == "MTS":
                material = int(card[1])  # MTS <material> <string>: material first
                assert material not in material_string, f"material {material} has two material strings"
                material_string[material] = string
            elif card[0] == "EGS":
                edges_of[string].append((int(card[1]), int(card[2])))
    assert sorted(kind_of) == list(range(1, len(kind_of) + 1)), "string ids run 1..max with no gap"
    top = int(np.max(materials))
    assert sorted(material_string) == list(range(1, top + 1)), \
        f"every material id 1..{top} has its MTS card (AdH makes every id up to the highest a material)"
    properties: Dict[str, Set[int]] = defaultdict(set)
    friction: Set[int] = set()
    for card in cards:
        if card[0] == "MP" and card[1] in ("ML", "SRT", "EVS"):
            properties[card[1]].add(int(card[2]))
        if card[:2] == ["FR", "MNG"]:
            friction.add(int(card[2]))
    for name in ("ML", "SRT", "EVS"):
        assert properties[name] == set(range(1, top + 1)), f"MP {name} for every material id 1..{top}, keyed by id"
    assert friction == set(material_string.values()), "FR MNG for every material string"
    opened: Dict[int, List[str]] = defaultdict(list)
    for card in cards:
        if card[0] in OPENING_CARDS:
            assert card[:2] not in (["NB", "DIS"], ["NB", "OTW"]), \
                f"{' '.join(card[:2])} misbehaves in AdH 4.31 (NaN, or a collapsing time step): not generated"
            string = int(card[2] if card[0] in ("NB", "DB") else card[1])
            assert string in kind_of, f"{' '.join(card)} names string {string}, which is not defined"
            opened[string].append(" ".join(card[:2]))
            for ident in card[3:]:
                assert int(ident) in series, f"{' '.join(card)} names series {ident}, which does not exist"
    for string, kind in kind_of.items():
        if kind != "material":
            assert opened.get(string), f"{kind} string {string} is used by no card: fatal at AdH's first time step"
    directed = {(int(a) + 1, int(b) + 1) for t in triangles.tolist() for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
    for string, edges in edges_of.items():
        assert all(edge in directed for edge in edges), f"edge string {string}: every edge is an element edge, mesh on its left"
    times = {card[1]: float(card[2]) for card in cards if card[0] == "TC"}
    assert "T0" in times and times["TF"] > times["T0"], "TC T0 and a later TC TF"
    return {"strings": kind_of, "opened": opened, "series": series, "cards": cards, "edges": edges_of,
            "material_strings": material_string}
