#!/usr/bin/env python3
"""Reference R2R evaluator: the logic of the official evaluation (Anderson et al. 2018,
Matterport3DSimulator tasks/R2R/eval.py and utils.load_nav_graphs), re-implemented with the
Python standard library only (no networkx, no numpy), plus nDTW / SDTW / CLS as defined by
Ilharco et al. 2019 and Jain et al. 2019 (the definitions VLN-DUET's evaluation uses).

It exists to check `vlnbound eval` against an independent implementation:

    python3 tests/reference/r2r_eval.py --data DIR --split val_unseen --preds FILE [--lazy]

prints one JSON object: the summary (official names) and per-episode values keyed by
instr_id. Like the official evaluation it fails (non-zero exit, message on stderr) on a
missing instr_id, a trajectory that does not start at the episode start, or a move between
viewpoints without an edge; entries with unknown instr_ids and repeated entries are ignored.

Semantics kept from the official code:
- graph: for every included viewpoint i and every j with unobstructed[i][j] and j included,
  an undirected edge weighted by the Euclidean distance of the pose translations
  (pose[3], pose[7], pose[11]); unobstructed must be symmetric. Viewpoints without edges are
  not in the graph.
- distances: all-pairs shortest paths over the scans of the split (Dijkstra from every node;
  --lazy computes a source only when it is first needed, which gives the same numbers faster).
- instr_ids: '<path_id>_<k>' for k in 0, 1, 2 of every path.
- NE: distance final -> goal; oracle error: the first visited viewpoint of minimal distance to
  the goal; TL: sum over consecutive points of their shortest-path distance; steps:
  len(trajectory) - 1; success: NE < 3.0; SPL: success * d(start, goal) / max(TL, d(start, goal)).
- nDTW / CLS use the trajectory with consecutive repeated viewpoints collapsed.
"""

import argparse
import heapq
import json
import math
import sys

ERROR_MARGIN = 3.0
INSTRUCTIONS_PER_PATH = 3


def load_graph(data_dir, scan):
    """Adjacency {viewpoint: {neighbour: weight}} of a scan, as load_nav_graphs builds it."""
    with open('%s/mp3d/connectivity/%s_connectivity.json' % (data_dir, scan)) as f:
        data = json.load(f)
    adjacency = {}
    for i, item in enumerate(data):
        if not item['included']:
            continue
        for j, conn in enumerate(item['unobstructed']):
            if conn and data[j]['included']:
                assert data[j]['unobstructed'][i], 'Graph should be undirected'
                a, b = item['pose'], data[j]['pose']
                weight = ((a[3] - b[3]) ** 2 + (a[7] - b[7]) ** 2 + (a[11] - b[11]) ** 2) ** 0.5
                adjacency.setdefault(item['image_id'], {})[data[j]['image_id']] = weight
                adjacency.setdefault(data[j]['image_id'], {})[item['image_id']] = weight
    return adjacency


def dijkstra(adjacency, source):
    dist = {source: 0.0}
    done = set()
    heap = [(0.0, source)]
    while heap:
        d, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        for v, w in adjacency[u].items():
            nd = d + w
            if v not in dist or nd < dist[v]:
                dist[v] = nd
                heapq.heappush(heap, (nd, v))
    return dist


class Distances:
    """distances[scan][a][b], all pairs up front (official) or on first use (--lazy)."""

    def __init__(self, graphs, lazy):
        self.graphs = graphs
        self.rows = {scan: {} for scan in graphs}
        if not lazy:
            for scan, adjacency in graphs.items():
                for source in adjacency:
                    self.rows[scan][source] = dijkstra(adjacency, source)

    def __call__(self, scan, a, b):
        rows = self.rows[scan]
        if a not in rows:
            if a not in self.graphs[scan]:
                raise KeyError(a)
            rows[a] = dijkstra(self.graphs[scan], a)
        return rows[a][b]


def ndtw(dist, prediction, reference):
    inf = float('inf')
    m = len(reference)
    prev = [0.0] + [inf] * m
    for p in prediction:
        cur = [inf] * (m + 1)
        for j in range(1, m + 1):
            cur[j] = dist(p, reference[j - 1]) + min(prev[j], cur[j - 1], prev[j - 1])
        prev = cur
    return math.exp(-prev[m] / (ERROR_MARGIN * m))


def cls(dist, prediction, reference):
    def length(nodes):
        return sum(dist(a, b) for a, b in zip(nodes[:-1], nodes[1:]))

    coverage = sum(math.exp(-min(dist(u, v) for v in prediction) / ERROR_MARGIN) for u in reference) / len(reference)
    expected = coverage * length(reference)
    score = expected / (expected + abs(expected - length(prediction)))
    return coverage * score


def collapse(viewpoints):
    out = []
    for v in viewpoints:
        if not out or out[-1] != v:
            out.append(v)
    return out


def evaluate(data_dir, split, preds_file, lazy):
    with open('%s/r2r/R2R_%s.json' % (data_dir, split)) as f:
        items = json.load(f)
    gt = {}
    instr_ids = set()
    for item in items:
        gt[item['path_id']] = item
        instr_ids.update('%d_%d' % (item['path_id'], k) for k in range(INSTRUCTIONS_PER_PATH))
    graphs = {scan: load_graph(data_dir, scan) for scan in sorted({item['scan'] for item in items})}
    distances = Distances(graphs, lazy)
    remaining = set(instr_ids)
    episodes = {}
    with open(preds_file) as f:
        submission = json.load(f)
    for entry in submission:
        instr_id = entry['instr_id']
        if instr_id not in remaining:
            continue
        remaining.remove(instr_id)
        episodes[instr_id] = score_item(gt[int(instr_id.split('_')[0])], entry['trajectory'], graphs, distances)
    assert len(remaining) == 0, 'Trajectories not provided for %d instruction ids: %s' % (
        len(remaining), sorted(remaining)[:10])
    return summarise(episodes), episodes


def score_item(gt, trajectory, graphs, distances):
    scan = gt['scan']
    start, goal = gt['path'][0], gt['path'][-1]
    assert start == trajectory[0][0], 'Result trajectories should include the start position'
    dist = lambda a, b: distances(scan, a, b)
    viewpoints = [point[0] for point in trajectory]
    nav_error = dist(viewpoints[-1], goal)
    nearest, nearest_d = viewpoints[0], dist(viewpoints[0], goal)
    for v in viewpoints:
        if dist(v, goal) < nearest_d:
            nearest, nearest_d = v, dist(v, goal)
    length = 0.0
    for prev, curr in zip(viewpoints[:-1], viewpoints[1:]):
        if prev != curr and curr not in graphs[scan].get(prev, {}):
            raise AssertionError('trajectory moves from %s to %s but the navigation graph contains no edge' % (prev, curr))
        length += dist(prev, curr)
    shortest = dist(start, goal)
    success = nav_error < ERROR_MARGIN
    path = collapse(viewpoints)
    n = ndtw(dist, path, gt['path'])
    return {
        'nav_error': nav_error,
        'oracle_error': dist(nearest, goal),
        'steps': len(trajectory) - 1,
        'length': length,
        'shortest_path_length': shortest,
        'success': success,
        'oracle_success': dist(nearest, goal) < ERROR_MARGIN,
        'spl': shortest / max(length, shortest) if success else 0.0,
        'ndtw': n,
        'sdtw': n if success else 0.0,
        'cls': cls(dist, path, gt['path']),
    }


def summarise(episodes):
    values = list(episodes.values())
    n = len(values)
    mean = lambda key: sum(float(e[key]) for e in values) / n
    return {
        'episodes': n,
        'nav_error': mean('nav_error'),
        'oracle_error': mean('oracle_error'),
        'steps': mean('steps'),
        'lengths': mean('length'),
        'success_rate': sum(1 for e in values if e['success']) / float(n),
        'oracle_rate': sum(1 for e in values if e['oracle_success']) / float(n),
        'spl': mean('spl'),
        'ndtw': mean('ndtw'),
        'sdtw': mean('sdtw'),
        'cls': mean('cls'),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--data', required=True)
    parser.add_argument('--split', default='val_unseen')
    parser.add_argument('--preds', required=True)
    parser.add_argument('--lazy', action='store_true', help='compute shortest paths on first use')
    parser.add_argument('--summary-only', action='store_true')
    args = parser.parse_args()
    try:
        summary, episodes = evaluate(args.data, args.split, args.preds, args.lazy)
    except (AssertionError, KeyError, IndexError, TypeError) as e:
        print('error: %s: %r' % (type(e).__name__, e), file=sys.stderr)
        sys.exit(1)
    out = {'summary': summary}
    if not args.summary_only:
        out['episodes'] = episodes
    json.dump(out, sys.stdout)
    print()


if __name__ == '__main__':
    main()
