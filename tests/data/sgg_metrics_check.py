#!/usr/bin/env python3
# bench/paper-sgg's metrics and baselines (bench/sgg_metrics.py) against hand-computed values.
# Prints "ok" or fails with an assertion naming the case.
import os, sys
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bench"))
import sgg_metrics as m

close = lambda a, b: abs(a - b) < 1e-12

# AP: positives at ranks 1 and 3 of 4 -> (1/1 + 2/3) / 2.
assert close(m.average_precision([1, 0, 1, 0], [0.9, 0.8, 0.7, 0.1]), (1 + 2 / 3) / 2)
# Tied scores count together: one threshold, precision 1/2.
assert close(m.average_precision([1, 0], [0.5, 0.5]), 0.5)
# A constant score gives the prevalence, whatever the order of the rows.
assert close(m.average_precision([0, 0, 1, 0, 1], [0.3] * 5), 0.4)
# Perfect ranking -> 1; no positive -> None (left out of a mean).
assert close(m.average_precision([0, 1, 1], [0.1, 0.8, 0.9]), 1.0)
assert m.average_precision([0, 0], [0.2, 0.4]) is None

# Per-pixel scores: pred [[0, 1], [2, 2]] against truth [[0, 2], [2, 1]].
s = m.pixel_scores(np.array([[0, 1], [2, 2]]), np.array([[0, 2], [2, 1]]))
for got, want in zip(s["f1"], [1.0, 0.0, 0.5, 0.5]):
    assert close(got, want), s
for got, want in zip(s["iou"], [1.0, 0.0, 1 / 3, (1 + 1 / 3) / 3]):
    assert close(got, want), s

# Flipping a pair swaps left/right, front/behind, larger/smaller; "neither" stays.
assert m.flip_pair([1, 0, 0, 1], 1) == ([0, 1, 1, 0], 0)
assert m.flip_pair([0, 0, 1, 0], -1) == ([0, 0, 0, 1], -1)

# orient: a flipped pair swaps its masks and classes with its labels.
items = [(0, 10, 11, [1, 0, 1, 0], 1, "chair", "table")] * 50
out = m.orient({"items": items}, np.random.default_rng(3))
flipped = [o for o in out if o[1] == 11]
assert 0 < len(flipped) < 50
assert all(o == (0, 11, 10, [0, 1, 0, 1], 0, "table", "chair") for o in flipped)
assert all(o == items[0] for o in out if o[1] == 10)

# The informed guess: per class pair (both orders counted), else the share over all pairs.
train = [(0, 0, 1, [1, 0, 0, 0], 0, "chair", "table"), (0, 0, 1, [1, 0, 1, 0], 1, "table", "chair")]
test = [(0, 0, 1, [0, 0, 0, 0], 0, "chair", "table"), (0, 0, 1, [0, 0, 0, 0], 0, "bed", "lamp")]
sp, vol = m.informed_guess(train, test)
assert np.allclose(sp, [[0.5, 0.5, 0, 0.5], [0.5, 0.5, 0.25, 0.25]]), sp
assert np.allclose(vol, [0.0, 0.5]), vol

# pair_scores: a perfect scorer has mAP 1; the volume's two predicates read one score.
items = [(0, 0, 1, [1, 0, 1, 0], 1, "a", "b"), (0, 0, 1, [0, 1, 0, 1], 0, "b", "a")]
r = m.pair_scores(items, np.array([[0.9, 0.1, 0.8, 0.2], [0.1, 0.9, 0.3, 0.7]]), np.array([0.8, 0.3]))
assert close(r["spatial"]["mAP"], 1.0) and close(r["volume"]["mAP"], 1.0), r
r = m.pair_scores(items, np.array([[0.1, 0.9, 0.2, 0.8], [0.9, 0.1, 0.7, 0.3]]), np.array([0.3, 0.8]))
assert close(r["spatial"]["mAP"], 0.5) and close(r["volume"]["mAP"], 0.5), r

# Average masks: each pixel's most frequent label, overall and per class (unseen: overall).
t = lambda a, b: np.array([[a, b]])
crops = {"targets": np.stack([t(2, 0), t(2, 0), t(2, 1), t(1, 1), t(1, 1)]),
         "classes": ["a", "a", "a", "b", "b"]}
avg, per_class = m.average_masks(crops, {"classes": ["a", "b", "c"]})
assert (avg == np.array([[[2, 1]]] * 3)).all(), avg
assert (per_class == np.array([[[2, 0]], [[1, 1]], [[2, 1]]])).all(), per_class
print("ok")
