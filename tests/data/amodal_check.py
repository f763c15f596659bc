#!/usr/bin/env python3
# Reads sg3d export's kins/ and cocoa/ files as the amodal loaders do (numpy only: pycocotools
# is no Debian package) and checks them against the same export's COCO files:
#  - kins (KINS-2020 keys, as AIStron's prepare_kins2020 and the KINS loaders read them):
#    every annotation of the COCO file once, a_bbox / i_bbox / a_area / i_area equal to its
#    amodal_bbox / bbox / amodal_area / area; a_segm and i_segm lists of polygons of at least 3
#    vertices inside the image, the largest first, rasterised back (pixel centres inside, even-odd)
#    close to the masks; ico_id a depth order (1..n per image);
#  - cocoa (the amodalAPI's Amodal class: annotations with regions): one annotation per image,
#    regions in order 1..n, each with one polygon, occlude_rate the occluded fraction, and for an
#    occluded region visible_mask equal to the COCO mask and invisible_mask exactly amodal minus
#    visible; depth_constraint one "i-j" per occludes relationship; an object in front of another
#    never comes after it; the structure's stuff regions (isStuff 1) after the objects, one per
#    class of the view's record, hidden part = amodal − visible, each occluded by the objects
#    whose visible pixels cover its hidden part.
# Usage: amodal_check.py EXPORT_DIR SPLIT...; prints "ok" and the median IoUs, or fails.
import json, os, sys
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts"))
from sg3d_dataset import decode_mask

out, splits = sys.argv[1], sys.argv[2:]


def rasterise(polygons, h, w):
    """Pixels whose centre lies inside any polygon (even-odd rule per polygon)."""
    m = np.zeros((h, w), bool)
    for poly in polygons:
        p = np.asarray(poly, float).reshape(-1, 2)
        # Only the polygon's box can be inside.
        x_lo, y_lo = (int(max(np.floor(v), 0)) for v in p.min(0))
        x_hi, y_hi = int(min(np.ceil(p[:, 0].max()), w)), int(min(np.ceil(p[:, 1].max()), h))
        ys, xs = np.mgrid[y_lo:y_hi, x_lo:x_hi] + 0.5
        inside = np.zeros(ys.shape, bool)
        for (x0, y0), (x1, y1) in zip(p, np.roll(p, -1, 0)):
            crosses = (y0 > ys) != (y1 > ys)
            with np.errstate(divide="ignore", invalid="ignore"):
                xc = x0 + (ys - y0) * (x1 - x0) / (y1 - y0)
            inside ^= crosses & (xs < xc)
        m[y_lo:y_hi, x_lo:x_hi] |= inside
    return m


def iou(a, b):
    return (a & b).sum() / max((a | b).sum(), 1)


def check_polygons(polys, h, w, what):
    assert isinstance(polys, list) and polys, what
    for p in polys:
        assert len(p) % 2 == 0 and len(p) >= 6, what
        xs, ys = p[0::2], p[1::2]
        assert min(xs) >= 0 and max(xs) <= w and min(ys) >= 0 and max(ys) <= h, what


ious = []
stuff_regions = 0
for split in splits:
    coco = json.load(open(os.path.join(out, "coco", f"instances_{split}.json")))
    images = {i["id"]: i for i in coco["images"]}
    truth = {a["id"]: a for a in coco["annotations"]}
    records = {}
    for i in coco["images"]:
        records[i["id"]] = json.load(open(os.path.join(out, "json", i["file_name"][:-4] + ".json")))
    # --- kins ---
    kins = json.load(open(os.path.join(out, "kins", f"{split}.json")))
    assert [i["id"] for i in kins["images"]] == [i["id"] for i in coco["images"]]
    assert kins["categories"] == coco["categories"]
    assert sorted(a["id"] for a in kins["annotations"]) == sorted(truth)
    orders = {}
    for a in kins["annotations"]:
        t, im = truth[a["id"]], images[a["image_id"]]
        h, w = im["height"], im["width"]
        assert (a["a_bbox"], a["i_bbox"], a["a_area"], a["i_area"], a["category_id"]) == (
            t["amodal_bbox"], t["bbox"], t["amodal_area"], t["area"], t["category_id"]), a["id"]
        for key, mask_key in [("a_segm", "amodal_segmentation"), ("i_segm", "segmentation")]:
            check_polygons(a[key], h, w, f"kins {a['id']} {key}")
            areas = [rasterise([p], h, w).sum() for p in a[key]]
            assert areas == sorted(areas, reverse=True) or len(areas) == 1 or \
                areas[0] >= max(areas[1:]) - 2, f"kins {a['id']} {key}: largest polygon not first"
            if t[key.replace("a_segm", "amodal_area").replace("i_segm", "area")] >= 50:
                ious.append(iou(rasterise(a[key], h, w), decode_mask(t[mask_key])))
        orders.setdefault(a["image_id"], []).append(a["ico_id"])
    for image_id, o in orders.items():
        assert sorted(o) == list(range(1, len(o) + 1)), f"kins image {image_id}: ico_id {o}"
    # --- cocoa ---
    cocoa = json.load(open(os.path.join(out, "cocoa", f"{split}.json")))
    assert sorted(a["image_id"] for a in cocoa["annotations"]) == sorted(images)
    for ann in cocoa["annotations"]:
        im, rec = images[ann["image_id"]], records[ann["image_id"]]
        h, w = im["height"], im["width"]
        by_object = {o["object_id"]: o for o in rec["objects"]}
        regions = [r for r in ann["regions"] if not r["isStuff"]]
        stuff = [r for r in ann["regions"] if r["isStuff"]]
        assert [r["order"] for r in ann["regions"]] == list(range(1, len(ann["regions"]) + 1))
        assert ann["size"] == len(ann["regions"]) and len(regions) == len(rec["objects"])
        assert ann["regions"][:len(regions)] == regions, "stuff before an object"
        order = {r["object_id"]: r["order"] for r in regions}
        # Stuff: one region per class the record has, its amodal mask a superset of the visible
        # one, the hidden part exactly amodal minus visible, occluded by the objects covering it.
        assert [r["name"] for r in stuff] == [s["class"] for s in rec["stuff"]]
        stuff_pairs = []
        stuff_regions += len(stuff)
        for r, s in zip(stuff, rec["stuff"]):
            amodal, visible = decode_mask(s["amodal_segmentation"]), decode_mask(s["segmentation"])
            assert (visible & ~amodal).sum() == 0 and r["area"] == s["amodal_area"] == amodal.sum()
            assert abs(r["occlude_rate"] - (1 - s["area"] / s["amodal_area"])) < 1e-9
            check_polygons([r["segmentation"]], h, w, f"cocoa stuff {ann['image_id']}")
            if s["area"] < s["amodal_area"]:
                hidden = decode_mask(r["invisible_mask"])
                assert (hidden == (amodal & ~visible)).all() and r["visible_mask"] == s["segmentation"]
                for o in regions:
                    if (decode_mask(by_object[o["object_id"]]["segmentation"]) & hidden).any():
                        stuff_pairs.append(f"{o['order']}-{r['order']}")
            else:
                assert "invisible_mask" not in r
        for r in regions:
            t = by_object[r["object_id"]]
            check_polygons([r["segmentation"]], h, w, f"cocoa {ann['image_id']}")
            assert r["occlude_rate"] == t["occluded_fraction"] and r["area"] == t["amodal_area"]
            assert r["name"] == t["class"] and r["isStuff"] == 0
            occluded = t["area"] < t["amodal_area"]
            assert ("visible_mask" in r) == occluded and ("invisible_mask" in r) == occluded
            if occluded:
                assert r["visible_mask"] == t["segmentation"]
                amodal, visible = decode_mask(t["amodal_segmentation"]), decode_mask(t["segmentation"])
                assert (decode_mask(r["invisible_mask"]) == (amodal & ~visible)).all()
        pairs = [f"{order[x['subject']]}-{order[x['object']]}" for x in rec["relationships"]
                 if x["predicate"] == "occludes"]
        assert ann["depth_constraint"] == ",".join(pairs + stuff_pairs), ann["depth_constraint"]
        for x in rec["relationships"]:
            if x["predicate"] == "in front of":
                assert order[x["subject"]] < order[x["object"]]
            if x["predicate"] == "behind":
                assert order[x["subject"]] > order[x["object"]]

assert ious, "no mask of 50 pixels to compare"
assert stuff_regions, "no stuff region"
assert np.median(ious) > 0.95, f"polygons far from the masks: median IoU {np.median(ious):.3f}"
print("ok")
print(f"median IoU {np.median(ious):.3f} over {len(ious)} masks", file=sys.stderr)
