#!/usr/bin/env python3
# Reads sg3d export's scene-graph files as the Scene-Graph-Benchmark loaders do (load_info,
# load_image_filenames, load_graphs of its visual_genome.py) and checks every invariant they
# assume, that each image's boxes and relationships are its JSON's, and that load_graphs's own
# selection (split flag, images without boxes or relationships dropped, val the first
# num_val_im) gives exactly each split's views under both filter_empty_rels settings.
# Usage: sgg_check.py EXPORT_DIR NUM_VAL; prints "ok" or fails with an assertion.
import json, os, sys

import h5py
import numpy as np

out, num_val = sys.argv[1], int(sys.argv[2])
sgg = os.path.join(out, "sgg")
info = json.load(open(os.path.join(sgg, "VG-SGG-dicts-with-attri.json")))
for kind in ("label", "predicate", "attribute"):
    to_idx = info[kind + "_to_idx"]
    assert sorted(to_idx.values()) == list(range(1, len(to_idx) + 1)), kind  # 1-based, contiguous
    assert all(info["idx_to_" + kind][str(v)] == k for k, v in to_idx.items()), kind
    to_idx["__background__"] = 0
classes = sorted(info["label_to_idx"], key=lambda k: info["label_to_idx"][k])
predicates = sorted(info["predicate_to_idx"], key=lambda k: info["predicate_to_idx"][k])

images = json.load(open(os.path.join(sgg, "image_data.json")))
for im in images:
    assert "%d.jpg" % im["image_id"] not in ("1592.jpg", "1722.jpg", "4616.jpg", "4617.jpg")
    assert os.path.exists(os.path.join(sgg, "VG_100K", "%d.jpg" % im["image_id"]))

h5 = h5py.File(os.path.join(sgg, "VG-SGG-with-attri.h5"), "r")
n = len(images)
for key in ("split", "img_to_first_box", "img_to_last_box", "img_to_first_rel", "img_to_last_rel"):
    assert h5[key].shape == (n,), key
assert h5["labels"].shape[1] == 1 and h5["attributes"].shape[1] == 10
assert h5["relationships"].shape[1] == 2 and h5["predicates"].shape[1] == 1
all_labels = h5["labels"][:, 0]
all_boxes = h5["boxes_1024"][:].astype(np.float64)
assert np.all(all_boxes[:, :2] >= 0)  # the loaders' sanity checks
assert np.all(all_boxes[:, 2:] > 0)
all_boxes[:, :2] = all_boxes[:, :2] - all_boxes[:, 2:] / 2
all_boxes[:, 2:] = all_boxes[:, :2] + all_boxes[:, 2:]
relations = h5["relationships"][:]
rel_predicates = h5["predicates"][:, 0]
assert np.all(all_labels >= 1) and np.all(all_labels < len(classes))
assert np.all(rel_predicates >= 1) and np.all(rel_predicates < len(predicates))
split = h5["split"][:]
seen = 0
view_split, has_boxes, has_rels = [], [], []
for i, im in enumerate(images):
    view = json.load(open(os.path.join(out, "json", im["url"][:-4] + ".json")))
    view_split.append(view["image"]["split"])
    usable = bool(view["objects"]) and bool(view["relationships"])
    expected = {"val": 0 if usable else 1, "train": 0, "test": 2}[view["image"]["split"]]
    assert split[i] == expected, (i, split[i], view["image"]["split"])
    has_boxes.append(bool(view["objects"]))
    has_rels.append(bool(view["relationships"]))
    first, last = h5["img_to_first_box"][i], h5["img_to_last_box"][i]
    objects = view["objects"]
    if first < 0:
        assert last < 0 and not objects
        continue
    boxes = all_boxes[first:last + 1] / 1024 * max(im["width"], im["height"])
    assert len(boxes) == len(objects)
    for box, o in zip(boxes, objects):
        assert classes[all_labels[first + objects.index(o)]] == o["class"]
        x, y, w, h = o["bbox"]
        assert abs(box[0] - x) <= 2 and abs(box[2] - (x + w)) <= 2, (box, o["bbox"])
        assert box[0] >= -1 and box[2] <= im["width"] + 1 and box[3] <= im["height"] + 1
    r0, r1 = h5["img_to_first_rel"][i], h5["img_to_last_rel"][i]
    rels = [] if r0 < 0 else list(range(r0, r1 + 1))
    assert len(rels) == len(view["relationships"])
    ids = [o["object_id"] for o in objects]
    for k, r in zip(rels, view["relationships"]):
        s, o = relations[k] - first
        assert 0 <= s < len(objects) and 0 <= o < len(objects) and s != o
        assert (ids[s], predicates[rel_predicates[k]], ids[o]) == (
            r["subject"], r["predicate"], r["object"])
    seen += 1
assert seen > 0

# load_graphs's selection of rows, as its code does it.
def selected(which, filter_empty_rels):
    mask = split == (2 if which == "test" else 0)
    mask &= h5["img_to_first_box"][:] >= 0
    if filter_empty_rels:
        mask &= h5["img_to_first_rel"][:] >= 0
    index = np.where(mask)[0]
    if num_val > 0:
        if which == "val":
            index = index[:num_val]
        elif which == "train":
            index = index[num_val:]
    return set(int(i) for i in index)

for which in ("train", "val", "test"):
    if which == "val" and num_val == 0:
        continue  # no val split: the loader would read train as val, as the summary says
    for filter_empty_rels in (True, False):
        need_rels = filter_empty_rels or which == "val"
        views = {i for i in range(n) if view_split[i] == which and has_boxes[i]
                 and (has_rels[i] or not need_rels)}
        got = selected(which, filter_empty_rels)
        assert got == views, (which, filter_empty_rels, sorted(got ^ views)[:10])
print("ok")
