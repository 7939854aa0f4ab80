#!/usr/bin/env python3
"""Derive the detector-vocabulary tables of the vocab-mapper plugin from the label tables.

Inputs (hand-written, in plugins/vocab-mapper/data/):
  nav_vocabulary.tsv  the navigation terms and their aliases
  dropped.tsv         labels dropped in every vocabulary (structure, parts, catch-alls)
  mpcat40.tsv         mpcat40 category -> navigation term
and the label tables of the data directory (labels/, see the data README).

Outputs (plugins/vocab-mapper/data/, embedded in the plugin at build time):
  scannet20.tsv, scannet200.tsv, nyu40.tsv, matterport_raw.tsv
      one row per label of the vocabulary: `label  nav  rule` (`nav` empty = dropped);
      `rule` says how the row was derived
  nav_term_counts.tsv
      per navigation term: instructions of R2R train that mention it (term or alias, longest
      match first), and REVERIE objects (all 90 scans) whose raw name maps to it
  nav_term_ranking.tsv
      the terms ranked by those R2R train mentions (most first; ties in nav_vocabulary.tsv
      order): the plugin's `core_k` keeps the first K (the core vocabulary)

Each label is mapped by the first rule that applies:
  dropped    the label is in dropped.tsv
  alias      the label is a term or an alias
  head       the longest trailing run of words that is a term, an alias or dropped, searched
             before the first connector word (`bath cabinet` -> cabinet, `kitchen wall` ->
             dropped, `basket of towels` -> basket, `window / other room` -> window)
  category   (matterport-raw, scannet200) the label table's cleaned `category` column is a
             term or an alias, or has one as its head
  nyu40      (scannet200) the label table's NYU40 class is a term or an alias
  mpcat40    the label's mpcat40 category through mpcat40.tsv (for NYU40: the mpcat40
             category that lists the NYU40 class)
  typo       a known misspelling in a class list (`showercurtrain`)
  unmapped   nothing applies: dropped

Labels are compared after the normalisation of vlnbound_core::text (lower case; `#`, `_`, `-`,
`/` as spaces; trailing instance numbers dropped; each word made singular), which this script
reproduces.

Standard library only. Usage:
  python3 scripts/derive_vocab_tables.py [DATA_DIR] [--out DIR]   (default: $VLNBOUND_DATA;
      --out writes the outputs there instead of the plugin's data/, to compare them)
"""

import csv
import json
import os
import sys
from collections import Counter, defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / "plugins" / "vocab-mapper" / "data"
OUT = SRC
TYPOS = {"showercurtrain": "shower curtain"}
# Words after which a label's head cannot lie (`basket of towels`, `chair /w books`,
# `window / other room`); the plugin's runtime fallback uses the same list (src/tables.rs).
CONNECTORS = {"of", "with", "w", "for", "in", "on", "under", "behind", "across", "from", "above", "below", "near", "at",
              "over", "and", "or", "into", "other", "otherroom", "outside", "reflection", "upstairs"}
HEADER = "# Derived by scripts/derive_vocab_tables.py from the label tables; do not edit by hand.\n"


def normalize_label(label):
    """vlnbound_core::text::normalize_label."""
    lowered = "".join(" " if c in "#_-/" else c.lower() for c in label)
    words = lowered.split()
    while len(words) > 1 and words[-1].isdigit():
        words.pop()
    return " ".join(words)


def singular(word):
    """vlnbound_core::text::singular."""
    keep = {"stairs", "glass", "grass", "bus", "lens", "dress", "news", "series", "steps", "class"}
    if len(word) <= 3 or word in keep or word.endswith("ss") or word.endswith("us") or word.endswith("is"):
        return word
    if word.endswith("ves"):
        stem = word[:-3]
        if any(stem.endswith(f) for f in ("shel", "hal", "wol", "lea", "loa", "thie", "cal", "scar", "hoo", "whar")):
            return stem + "f"
        if stem.endswith("kni") or stem.endswith("wi") or stem == "li":
            return stem + "fe"
        return stem + "ve"
    if word.endswith("ies"):
        return word[:-3] + "y"
    for suffix in ("ches", "shes", "sses", "xes"):
        if word.endswith(suffix):
            return word[:-2]
    return word[:-1] if word.endswith("s") else word


def key(label):
    """The lookup key of a label: what the plugin compares."""
    return " ".join(singular(w) for w in normalize_label(label).split(" ") if w)


def tokens(text):
    """vlnbound_core::text::tokens, made singular."""
    out, cur = [], ""
    for c in text:
        if c.isascii() and c.isalnum():
            cur += c.lower()
        elif c == "'":
            continue
        elif cur:
            out.append(cur)
            cur = ""
    if cur:
        out.append(cur)
    return [singular(t) for t in out]


def read_tsv(path):
    lines = [l for l in path.read_text().splitlines() if l and not l.startswith("#")]
    header = lines[0].split("\t")
    return [dict(zip(header, l.split("\t") + [""] * (len(header) - len(l.split("\t"))))) for l in lines[1:]]


class Vocabulary:
    def __init__(self):
        self.terms = []
        self.alias = {}  # key -> term
        for row in read_tsv(SRC / "nav_vocabulary.tsv"):
            term = row["term"]
            self.terms.append(term)
            for a in [term] + [a for a in row["aliases"].split(";") if a]:
                k = key(a)
                if k in self.alias and self.alias[k] != term:
                    sys.exit(f"nav_vocabulary.tsv: `{a}` is an alias of both `{self.alias[k]}` and `{term}`")
                self.alias[k] = term
        self.dropped = {key(r["label"]) for r in read_tsv(SRC / "dropped.tsv")}
        clash = sorted(k for k in self.dropped if k in self.alias)
        if clash:
            sys.exit(f"dropped.tsv and nav_vocabulary.tsv both list {clash}")
        self.mpcat40 = {r["label"]: r["nav"] for r in read_tsv(SRC / "mpcat40.tsv")}

    def lookup(self, label):
        """(term or '', rule) from the label itself, or None."""
        k = key(label)
        if k in self.dropped:
            return "", "dropped"
        if k in self.alias:
            return self.alias[k], "alias"
        words = k.split(" ")
        cut = next((i for i, w in enumerate(words) if w in CONNECTORS and i > 0), len(words))
        words = words[:cut]
        for start in range(0 if cut < len(k.split(" ")) else 1, len(words)):
            tail = " ".join(words[start:])
            if tail in self.alias:
                return self.alias[tail], "head"
            if tail in self.dropped:
                return "", "head"
        return None

    def via(self, label, rule):
        """A table column's value as evidence: alias or head match only."""
        if not label:
            return None
        hit = self.lookup(label)
        if hit is None or hit[1] == "dropped":
            return None
        return hit[0], rule

    def from_mpcat40(self, mpcat40):
        if mpcat40 in self.mpcat40:
            return self.mpcat40[mpcat40], "mpcat40"
        return None


def write_table(name, rows):
    path = OUT / name
    with open(path, "w") as f:
        f.write(HEADER)
        f.write("label\tnav\trule\n")
        for label, nav, rule in rows:
            f.write(f"{label}\t{nav}\t{rule}\n")
    mapped = sum(1 for _, nav, _ in rows if nav)
    rules = Counter(rule for _, _, rule in rows)
    print(f"{name}: {len(rows)} labels, {mapped} mapped; rules {dict(sorted(rules.items()))}")


def main():
    global OUT
    args = sys.argv[1:]
    if "--out" in args:
        i = args.index("--out")
        if i + 1 >= len(args):
            sys.exit("--out needs a directory")
        OUT = Path(args[i + 1])
        OUT.mkdir(parents=True, exist_ok=True)
        del args[i : i + 2]
    data = Path(args[0] if args else os.environ.get("VLNBOUND_DATA", ""))
    if not (data / "labels").is_dir():
        sys.exit("usage: derive_vocab_tables.py DATA_DIR (or set VLNBOUND_DATA)")
    labels = data / "labels"
    v = Vocabulary()

    def first(*candidates):
        for c in candidates:
            if c is not None:
                return c
        return ("", "unmapped")

    # ScanNet20 (mmdetection3d / ESAM order, with mmdetection3d's typo) and ScanNet200.
    lists = json.loads((labels / "label_lists.json").read_text())
    s20 = lists["scannet_seg20_mmdet3d_esam"]["classes"]
    rows = []
    for label in s20:
        hit = v.lookup(label)
        if hit is None and label in TYPOS:
            hit = (v.lookup(TYPOS[label]) or ("", ""))[0], "typo"
        rows.append((label, *first(hit, v.via(label.replace("other", ""), "head"))))
    write_table("scannet20.tsv", rows)

    scannet = {r["raw_category"]: r for r in csv.DictReader(open(labels / "scannetv2-labels.combined.tsv"), delimiter="\t")}
    rows = []
    for label in lists["scannet200_official"]["CLASS_LABELS_200"]:
        r = scannet.get(label, {})
        rows.append((label, *first(v.lookup(label), v.via(r.get("category"), "category"), v.via(r.get("nyu40class"), "nyu40"),
                                   v.from_mpcat40(r.get("mpcat40") or ""))))
    write_table("scannet200.tsv", rows)

    # NYU40 through the mpcat40 category that lists the NYU40 class.
    nyu_to_mpcat = {}
    for r in csv.DictReader(open(labels / "mpcat40.tsv", newline=""), delimiter="\t"):
        for n in (r.get("nyu40") or "").split(","):
            if n.strip():
                nyu_to_mpcat.setdefault(n.strip(), r["mpcat40"].strip())
    nyu40 = [l.strip() for l in (labels / "nyu_40_classes_enumerated.txt").read_text().splitlines() if l.strip()]
    write_table("nyu40.tsv", [(label, *first(v.lookup(label), v.from_mpcat40(nyu_to_mpcat.get(label, "")))) for label in nyu40])

    # Raw Matterport categories (REVERIE's names).
    mp = [r for r in csv.DictReader(open(labels / "matterport_category_mappings.tsv", newline=""), delimiter="\t")]
    rows = []
    for r in mp:
        label = r["raw_category"].strip()
        rows.append((label, *first(v.lookup(label), v.via(r["category"].strip(), "category"), v.from_mpcat40(r["mpcat40"].strip()))))
    write_table("matterport_raw.tsv", rows)
    raw_to_nav = {key(label): nav for label, nav, _ in rows}

    # Evidence: how often instructions mention each term, and how many REVERIE objects map to it.
    df = Counter()
    longest = max(len(k.split(" ")) for k in v.alias)
    for ep in json.loads((data / "r2r" / "R2R_train.json").read_text()):
        for text in ep["instructions"]:
            toks, i, seen = tokens(text), 0, set()
            while i < len(toks):
                for n in range(min(longest, len(toks) - i), 0, -1):
                    phrase = " ".join(toks[i : i + n])
                    if phrase in v.alias:
                        seen.add(v.alias[phrase])
                        i += n
                        break
                else:
                    i += 1
            df.update(seen)
    reverie = Counter()
    reverie_dir = data / "reverie_bbox"
    for f in sorted(reverie_dir.glob("*.json")):
        names = {}
        for objs in json.loads(f.read_text()).values():
            for oid, o in objs.items():
                if o["visible_pos"]:
                    names[oid] = o["name"]
        for n in names.values():
            reverie[raw_to_nav.get(key(n), "")] += 1
    with open(OUT / "nav_term_counts.tsv", "w") as f:
        f.write(HEADER)
        f.write("term\tr2r_train_instructions\treverie_objects\n")
        for term in v.terms:
            f.write(f"{term}\t{df[term]}\t{reverie[term]}\n")
    order = {t: i for i, t in enumerate(v.terms)}
    ranked = sorted(v.terms, key=lambda t: (-df[t], order[t]))
    with open(OUT / "nav_term_ranking.tsv", "w") as f:
        f.write(HEADER)
        f.write("rank\tterm\tr2r_train_instructions\n")
        for rank, term in enumerate(ranked, 1):
            f.write(f"{rank}\t{term}\t{df[term]}\n")
    total = sum(reverie.values())
    print(f"nav_term_counts.tsv: {len(v.terms)} terms; REVERIE objects mapped {total - reverie['']} of {total}")
    unused = [t for t in v.terms if df[t] == 0 and reverie[t] == 0]
    if unused:
        print(f"terms neither mentioned nor seen: {unused}")


if __name__ == "__main__":
    main()
