#!/usr/bin/env python3
# Reads sg3d export's sgg_coco/ and reltr/ files as their loaders do and checks that every
# image's boxes, classes and relationships are its JSON record's (stdlib only).
#  - sgg_coco: SGG-Benchmark's RelationDataset (sgg_benchmark/data/datasets/data.py): one
#    <split>/_annotations.coco.json, images in the same folder, annotations grouped by image in
#    file order, class and predicate indices from the sorted category and rel_category ids with a
#    background at 0, relationships through the annotation ids, filter_empty_rels keeping the
#    images with relationships.
#  - reltr: RelTR's CocoDetection (datasets/coco.py): <split>.json read as pycocotools does
#    (images by sorted id, an image's annotations in file order), rel.json[split][str(id)]
#    triples indexing those annotations, predicates into rel_categories.
# Usage: relation_coco_check.py EXPORT_DIR SPLIT...; prints "ok" or fails with an assertion.
import json, os, sys
from collections import defaultdict

out, splits = sys.argv[1], sys.argv[2:]
records = {}
for f in os.listdir(os.path.join(out, "json")):
    r = json.load(open(os.path.join(out, "json", f)))
    records[r["image"]["id"]] = r

def expected(rec):
    boxes = [(o["class"], tuple(o["bbox"])) for o in rec["objects"]]
    ids = [o["object_id"] for o in rec["objects"]]
    rels = sorted((ids.index(r["subject"]), ids.index(r["object"]), r["predicate"])
                  for r in rec["relationships"])
    return boxes, rels

seen = 0
for split in splits:
    # --- sgg_coco, as RelationDataset reads it (filter_empty_rels=True, build.py's setting) ---
    folder = os.path.join(out, "sgg_coco", split)
    data = json.load(open(os.path.join(folder, "_annotations.coco.json")))
    id_to_class = {c["id"]: c["name"] for c in data["categories"]}
    id_to_class[0] = "__background__"
    ind_to_classes = [id_to_class[i] for i in sorted(id_to_class)]
    id_to_pred = {p["id"]: p["name"] for p in data["rel_categories"]}
    assert 0 not in id_to_pred, "predicate id 0 is the loader's background"
    id_to_pred[0] = "__background__"
    ind_to_preds = [id_to_pred[i] for i in sorted(id_to_pred)]
    ann_by_img, rel_by_img = defaultdict(list), defaultdict(list)
    for a in data["annotations"]:
        ann_by_img[a["image_id"]].append(a)
    for r in data["rel_annotations"]:
        rel_by_img[r["image_id"]].append(r)
    loaded = 0
    for img in data["images"]:
        rec = records[img["id"]]
        assert rec["image"]["split"] == split
        if not rel_by_img[img["id"]]:
            assert not rec["relationships"]
            continue
        assert os.path.exists(os.path.join(folder, img["file_name"]))
        anns = ann_by_img[img["id"]]
        index = {a["id"]: k for k, a in enumerate(anns)}
        boxes = [(ind_to_classes[ind_to_classes.index(id_to_class[a["category_id"]])],
                  tuple(a["bbox"])) for a in anns]
        rels = sorted((index[r["subject_id"]], index[r["object_id"]],
                       ind_to_preds[ind_to_preds.index(id_to_pred[r["predicate_id"]])])
                      for r in rel_by_img[img["id"]])
        assert (boxes, rels) == expected(rec), img["file_name"]
        loaded += 1
    assert loaded == sum(1 for r in records.values()
                         if r["image"]["split"] == split and r["relationships"]), split
    seen += loaded

    # --- reltr, as CocoDetection with pycocotools reads it ---
    coco = json.load(open(os.path.join(out, "reltr", split + ".json")))
    rel = json.load(open(os.path.join(out, "reltr", "rel.json")))
    assert rel["rel_categories"][0] == "__background__"
    anns = defaultdict(list)
    for a in coco["annotations"]:
        anns[a["image_id"]].append(a)
    names = {c["id"]: c["name"] for c in coco["categories"]}
    ids = sorted(im["id"] for im in coco["images"])
    assert set(map(str, ids)) == set(rel[split]), split  # every image has its relation list
    for image_id in ids:
        rec = records[image_id]
        assert rec["image"]["split"] == split and rec["objects"] and rec["relationships"]
        boxes = [(names[a["category_id"]], tuple(a["bbox"])) for a in anns[image_id]]
        assert all(w > 0 and h > 0 for _, (x, y, w, h) in boxes)  # the loader's keep drops none
        triples = rel[split][str(image_id)]
        assert all(0 <= s < len(boxes) and 0 <= o < len(boxes) for s, o, p in triples)
        rels = sorted((s, o, rel["rel_categories"][p]) for s, o, p in triples)
        assert (boxes, rels) == expected(rec), image_id
    assert len(ids) == sum(1 for r in records.values() if r["image"]["split"] == split
                           and r["objects"] and r["relationships"]), split
assert seen > 0
print("ok")
