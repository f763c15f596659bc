"""Metrics and baselines of bench/paper-sgg (numpy only, tested by tests/data/sgg_metrics_check.py).

Pairs are tuples (view, query mask, other mask, spatial labels, volume label, query class,
other class): spatial labels [left of, right of, in front of, behind] of the query object to
the other, the volume label 1 (larger than), 0 (smaller than) or -1 (neither).
"""
import numpy as np

SPATIAL = ["left of", "right of", "in front of", "behind"]
VOLUME = ["larger than", "smaller than"]


def flip_pair(sp, vol):
    """The labels of the other object to the query: left and right, front and behind, larger
    and smaller swap."""
    return [sp[1], sp[0], sp[3], sp[2]], (1 - vol if vol >= 0 else -1)


def orient(data, rng):
    """Each pair once, the query object drawn at random: (view, query mask, other mask,
    spatial labels of the query to the other, volume label, query class, other class)."""
    out = []
    for vi, mi, mj, sp, vol, ci, cj in data["items"]:
        if rng.random() < 0.5:
            sp, vol = flip_pair(sp, vol)
            mi, mj, ci, cj = mj, mi, cj, ci
        out.append((vi, mi, mj, sp, vol, ci, cj))
    return out


def average_precision(y, s):
    """Non-interpolated AP over the distinct score thresholds (ties count together)."""
    y, s = np.asarray(y, float), np.asarray(s, float)
    if y.sum() == 0:
        return None
    order = np.argsort(-s, kind="mergesort")
    y, s = y[order], s[order]
    last = np.r_[np.nonzero(np.diff(s))[0], len(y) - 1]
    tp = np.cumsum(y)[last]
    precision = tp / (last + 1)
    recall = tp / tp[-1]
    return float(np.sum(np.diff(np.r_[0.0, recall]) * precision))


def pixel_scores(pred, truth):
    """F1 and IoU of each class (empty, occluded, visible) over all pixels, and their means."""
    f1, iou = [], []
    for c in range(3):
        tp = float(np.sum((pred == c) & (truth == c)))
        fp = float(np.sum((pred == c) & (truth != c)))
        fn = float(np.sum((pred != c) & (truth == c)))
        f1.append(2 * tp / (2 * tp + fp + fn) if tp + fp + fn else 0.0)
        iou.append(tp / (tp + fp + fn) if tp + fp + fn else 0.0)
    return {"f1": f1 + [sum(f1) / 3], "iou": iou + [sum(iou) / 3]}


def informed_guess(train_items, test_items):
    """The statistically informed guess: per (query class, other class) the share of training
    pairs with each predicate (both orders counted), else the share over all pairs."""
    stats = {}
    for _, _, _, sp, vol, ci, cj in train_items:
        for key, (s, v) in [((ci, cj), (sp, vol)), ((cj, ci), flip_pair(sp, vol))]:
            e = stats.setdefault(key, [np.zeros(4), 0, 0, 0])
            e[0] += s
            e[1] += 1
            if v >= 0:
                e[2] += v
                e[3] += 1
    all_sp = sum(e[0] for e in stats.values()) / sum(e[1] for e in stats.values())
    sp_score, vol_score = [], []
    for _, _, _, _, _, ci, cj in test_items:
        e = stats.get((ci, cj))
        sp_score.append(e[0] / e[1] if e else all_sp)
        vol_score.append(e[2] / e[3] if e and e[3] else 0.5)
    return np.array(sp_score), np.array(vol_score)


def average_masks(train, test):
    """The average amodal mask (each pixel's most frequent label over the training crops) and
    the average per class (the class known at test time; unseen classes take the average)."""
    onehot = lambda t: np.stack([(t == c).mean(0) for c in range(3)])
    avg = onehot(train["targets"]).argmax(0)
    classes = np.array(train["classes"])
    per_class = {c: onehot(train["targets"][classes == c]).argmax(0) for c in set(classes)}
    n = len(test["classes"])
    return (np.broadcast_to(avg, (n,) + avg.shape),
            np.stack([per_class.get(c, avg) for c in test["classes"]]))


def pair_scores(items, sp_score, vol_score):
    """mAP of spatial order over its 4 predicates, of relative volume over its 2."""
    y = np.array([r[3] for r in items], float)
    vol = np.array([r[4] for r in items])
    spatial = [average_precision(y[:, k], sp_score[:, k]) for k in range(4)]
    known = vol >= 0
    volume = [average_precision(vol[known] == 1, vol_score[known]),
              average_precision(vol[known] == 0, 1 - vol_score[known])]
    return {"spatial": {"mAP": float(np.mean(spatial)), "AP": dict(zip(SPATIAL, spatial))},
            "volume": {"mAP": float(np.mean(volume)), "AP": dict(zip(VOLUME, volume))}}
