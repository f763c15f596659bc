#!/usr/bin/env python3
# Reads sg3d export's psg/ as OpenPSG's PanopticSceneGraphDataset does (openpsg/datasets/psg.py:
# __init__, _init_cocoapi, get_ann_info; pipelines/loading.py: the panoptic PNG through
# panopticapi's rgb2id), with numpy and PIL in place of mmcv, and checks what it gets against
# the same export's json/ records:
#  - the file's keys; 80 thing classes (the class table's, in its order) and PSG's 53 stuff
#    classes; the export's predicates;
#  - the loader's splits (relations + 1, views without relations dropped, test = test_image_ids)
#    are exactly the train views with relations and the val and test views with relations;
#  - per image: segments_info and annotations zip one to one, xyxy boxes, labels in range,
#    relation indices into the segments, the bbox conversion _init_cocoapi makes non-negative;
#  - the PNG: every segment's pixels (rgb2id == id) number its area and fill its box exactly,
#    no pixel carries an id that is no segment's, a thing's pixels are its object's visible mask
#    in the record, a stuff segment's the record's structure mask of its class.
# Usage: psg_check.py EXPORT_DIR; prints "ok <images> <stuff segments>", or fails.
import glob, json, os, sys
from collections import defaultdict
import numpy as np
from PIL import Image

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
from sg3d_dataset import decode_mask

out = sys.argv[1]
STUFF_OF = {"wall": "wall-other-merged", "floor": "floor-other-merged", "ceiling": "ceiling-merged",
            "door": "door-stuff", "window": "window-other"}


def rgb2id(color):  # panopticapi.utils.rgb2id
    color = color.astype(np.int32)
    return color[:, :, 0] + 256 * color[:, :, 1] + 256 * 256 * color[:, :, 2]


dataset = json.load(open(os.path.join(out, "psg", "psg.json")))
assert list(dataset) == ["data", "thing_classes", "stuff_classes", "predicate_classes",
                         "test_image_ids", "val_image_ids"], list(dataset)
things, stuff = dataset["thing_classes"], dataset["stuff_classes"]
classes = things + stuff
assert len(things) == 80 and len(stuff) == 53 and len(set(classes)) == 133
assert things[0] == "person" and things[-1] == "toothbrush" and "dining table" in things
for s in STUFF_OF.values():
    assert s in stuff, s
predicates = dataset["predicate_classes"]

records = {}
for path in glob.glob(os.path.join(out, "json", "*.json")):
    r = json.load(open(path))
    records[str(r["image"]["id"])] = r

# psg.py __init__: predicates become 1-based, views without relations go, test_image_ids split.
for d in dataset["data"]:
    for r in d["relations"]:
        r[2] += 1
data = [d for d in dataset["data"] if len(d["relations"]) != 0]
train = [d for d in data if d["image_id"] not in dataset["test_image_ids"]]
test = [d for d in data if d["image_id"] in dataset["test_image_ids"]]
want = defaultdict(set)
for i, r in records.items():
    if r["relationships"]:
        want["train" if r["image"]["split"] == "train" else "test"].add(i)
assert {d["image_id"] for d in train} == want["train"], "train split"
assert {d["image_id"] for d in test} == want["test"], "test split"
assert set(dataset["val_image_ids"]) == {i for i, r in records.items()
                                         if r["image"]["split"] == "val"}

segments_seen = stuff_seen = 0
for d in dataset["data"]:  # every view, as the visualisation tools read them
    rec = records[d["image_id"]]
    h, w = d["height"], d["width"]
    assert (h, w) == (rec["image"]["height"], rec["image"]["width"])
    assert d["file_name"] == "images/" + rec["image"]["file_name"]
    assert os.path.exists(os.path.join(out, d["file_name"]))
    assert d["coco_image_id"] == d["image_id"]
    segs, anns = d["segments_info"], d["annotations"]
    assert len(segs) == len(anns)
    # _init_cocoapi: xyxy → xywh.
    for a in anns:
        x0, y0, x1, y1 = a["bbox"]
        assert a["bbox_mode"] == 0 and 0 <= x0 < x1 <= w and 0 <= y0 < y1 <= h, a
    # get_ann_info(all_bboxes=True) and the relation map.
    labels = np.array([a["category_id"] for a in anns], dtype=np.int64)
    assert ((labels >= 0) & (labels < len(classes))).all()
    rels = np.array(d["relations"], dtype=np.int32).reshape(-1, 3)
    if len(rels):
        assert rels[:, :2].max() < len(segs) and rels[:, 2].min() >= 1
        assert rels[:, 2].max() <= len(predicates)
        relation_map = np.zeros((len(segs), len(segs)), dtype=np.int64)
        relation_map[rels[:, 0], rels[:, 1]] = rels[:, 2]
    # loading.py: the PNG as RGB, rgb2id, a mask per segment.
    pan = rgb2id(np.asarray(Image.open(os.path.join(out, d["pan_seg_file_name"])).convert("RGB")))
    assert pan.shape == (h, w)
    ids = [s["id"] for s in segs]
    assert len(set(ids)) == len(ids) and 0 not in ids
    assert set(np.unique(pan)) <= set(ids) | {0}, "a pixel of no segment"
    objects = {a["object_id"]: a for a in rec["objects"]}
    structure = {s["class"]: s for s in rec.get("stuff", [])}
    for s, a in zip(segs, anns):
        assert s["category_id"] == a["category_id"] and s["iscrowd"] == 0
        mask = pan == s["id"]
        assert mask.sum() == s["area"], (d["image_id"], s)
        ys, xs = np.nonzero(mask)
        assert a["bbox"] == [xs.min(), ys.min(), xs.max() + 1, ys.max() + 1], (a, s)
        if s["isthing"]:
            assert s["category_id"] < 80
            o = objects[s["object_id"]]
            assert things[s["category_id"]] == o["class"]
            assert (decode_mask(o["segmentation"]) == mask).all(), "thing mask"
        else:
            name = stuff[s["category_id"] - 80]
            (cls,) = [c for c, n in STUFF_OF.items() if n == name]
            assert (decode_mask(structure[cls]["segmentation"]) == mask).all(), "stuff mask"
            stuff_seen += 1
        segments_seen += 1
    assert sum(1 for s in segs if not s["isthing"]) == len(structure)
    assert sum(1 for s in segs if s["isthing"]) == len(objects)
print("ok", len(dataset["data"]), stuff_seen)
