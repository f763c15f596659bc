#!/usr/bin/env python3
"""Reads what `sg3d export` writes, for training code (docs/EXPORT.md, "Reading an export").

An export with the coco and json formats (the defaults) holds, per split, a COCO instances file
(coco/instances_<split>.json: images, annotations with visible and amodal masks, categories,
predicates) and, per view, a JSON record (json/<stem>.json) with the same image and objects and
the view's relationships. This module joins them:

    from sg3d_dataset import Export
    ex = Export("data")                      # the export's folder
    for view in ex.views("train"):
        rgb = view.image()                   # H x W x 3 uint8 (needs python3-pil)
        for obj in view.objects:             # the COCO annotations, in file order
            vis = view.mask(obj)             # H x W bool, the visible mask
            amo = view.mask(obj, "amodal")   # H x W bool, the whole object
        for s, p, o in view.triples():       # object ids and predicate names
            ...

Needs numpy only (python3-numpy); `View.image()` needs PIL. Masks are COCO's compressed RLE
(column-major), decoded here as pycocotools decodes them. Every file is checked as it is read:
a missing field, a mask whose counts do not fill its size, or a record of another image fails
with one line naming the file and the field.

    python3 sg3d_dataset.py EXPORT_DIR          prints each split's views, objects, relations
    python3 sg3d_dataset.py EXPORT_DIR --dump   one JSON line per view: what this module sees,
                                                masks as [pixel count, sum of row-major index]
                                                (the export test compares them with sg3d's)
"""
import json
import os
import sys

import numpy as np


class ExportError(Exception):
    pass


def decode_counts(s):
    """COCO's compressed RLE string to its run lengths (pycocotools' rleFrString)."""
    counts, p, n = [], 0, len(s)
    while p < n:
        x, k, more = 0, 0, True
        while more:
            if p >= n:
                raise ExportError("RLE string ends inside a count")
            c = ord(s[p]) - 48
            if c < 0 or c > 63:
                raise ExportError(f"RLE string has a character out of range: {s[p]!r}")
            x |= (c & 0x1F) << (5 * k)
            more = bool(c & 0x20)
            p += 1
            k += 1
            if not more and (c & 0x10):
                x |= -1 << (5 * k)
        if len(counts) > 2:
            x += counts[-2]
        counts.append(x)
    return counts


def decode_mask(rle):
    """A COCO RLE ({"size": [h, w], "counts": str or list}) to an h x w bool array."""
    try:
        h, w = (int(v) for v in rle["size"])
        counts = rle["counts"]
    except (KeyError, TypeError, ValueError) as e:
        raise ExportError(f"a mask needs size [h, w] and counts ({e})")
    if isinstance(counts, str):
        counts = decode_counts(counts)
    counts = np.asarray(counts, dtype=np.int64)
    if (counts < 0).any() or counts.sum() != h * w:
        raise ExportError(f"a mask's counts sum to {int(counts.sum())}, not {h} x {w}")
    values = np.zeros(len(counts), dtype=bool)
    values[1::2] = True
    flat = np.repeat(values, counts)  # column-major: x outer, y inner
    return flat.reshape(w, h).T


class View:
    """One exported view: its COCO image record, its objects and its relationships."""

    def __init__(self, folder, image, objects, record):
        self.folder = folder
        self.image_record = image
        self.id = image["id"]
        self.file_name = image["file_name"]
        self.width, self.height = image["width"], image["height"]
        self.split = image.get("split")
        self.camera = image.get("camera")
        self.room_category = image.get("room_category")
        self.kind = image.get("view", {}).get("kind")  # panorama, image, sample, frame, camera, crop
        # A crop (--views crops) is centred on this object; None otherwise.
        self.centred_object = image.get("view", {}).get("object")
        self.objects = objects  # COCO annotations in file order
        self.by_id = {o["object_id"]: o for o in objects}
        self.relationships = record["relationships"]  # [{subject, predicate, object, ...}]

    def path(self):
        return os.path.join(self.folder, "images", self.file_name)

    def image(self):
        from PIL import Image  # python3-pil
        with Image.open(self.path()) as im:
            return np.asarray(im.convert("RGB"))

    def mask(self, obj, kind="visible"):
        """The object's visible or amodal mask (obj: an annotation or an object id)."""
        if not isinstance(obj, dict):
            obj = self.by_id[obj]
        rle = obj["segmentation"] if kind == "visible" else obj["amodal_segmentation"]
        m = decode_mask(rle)
        if m.shape != (self.height, self.width):
            raise ExportError(f"{self.file_name}: object {obj['object_id']}: mask is "
                              f"{m.shape[1]} x {m.shape[0]}, the image {self.width} x {self.height}")
        return m

    def triples(self, predicates=None):
        """(subject id, predicate, object id), optionally of the given predicates only."""
        return [(r["subject"], r["predicate"], r["object"]) for r in self.relationships
                if predicates is None or r["predicate"] in predicates]


class Export:
    """An export folder; views(split) joins its COCO file with its per-view JSON records."""

    def __init__(self, folder):
        self.folder = folder
        coco = os.path.join(folder, "coco")
        if not os.path.isdir(coco) or not os.path.isdir(os.path.join(folder, "json")):
            raise ExportError(f"{folder}: needs the coco and json formats (coco/ and json/)")
        self.split_names = sorted(f[len("instances_"):-len(".json")] for f in os.listdir(coco)
                                  if f.startswith("instances_") and f.endswith(".json"))
        self.categories = None
        self.predicates = None

    def splits(self):
        return list(self.split_names)

    def _load(self, path):
        try:
            with open(path) as f:
                return json.load(f)
        except (OSError, ValueError) as e:
            raise ExportError(f"{path}: {e}")

    def views(self, split):
        path = os.path.join(self.folder, "coco", f"instances_{split}.json")
        coco = self._load(path)
        for key in ["images", "annotations", "categories", "predicates"]:
            if not isinstance(coco.get(key), list):
                raise ExportError(f"{path}: '{key}': expected a list")
        self.categories = {c["id"]: c["name"] for c in coco["categories"]}
        self.predicates = list(coco["predicates"])
        by_image = {}
        for a in coco["annotations"]:
            by_image.setdefault(a["image_id"], []).append(a)
        out = []
        for image in coco["images"]:
            stem = os.path.splitext(image["file_name"])[0]
            rpath = os.path.join(self.folder, "json", stem + ".json")
            record = self._load(rpath)
            if record.get("image", {}).get("id") != image["id"]:
                raise ExportError(f"{rpath}: 'image.id': expected {image['id']} as in {path}")
            objects = by_image.get(image["id"], [])
            ids = {o["object_id"] for o in objects}
            for r in record.get("relationships", []):
                if r.get("subject") not in ids or r.get("object") not in ids:
                    raise ExportError(f"{rpath}: 'relationships': {r} names an object "
                                      "the view does not hold")
            out.append(View(self.folder, image, objects, record))
        return out


def mask_digest(m):
    ys, xs = np.nonzero(m)
    return [int(len(ys)), int((ys.astype(np.int64) * m.shape[1] + xs).sum())]


def main(argv):
    if len(argv) < 2 or argv[1].startswith("-"):
        sys.exit(__doc__.split("\n\n")[-1])
    try:
        ex = Export(argv[1])
        for split in ex.splits():
            views = ex.views(split)
            if "--dump" in argv:
                for v in views:
                    print(json.dumps({
                        "split": split, "image_id": v.id, "file_name": v.file_name,
                        "centred_object": v.centred_object,
                        "objects": [{"object_id": o["object_id"], "class": o["class"],
                                     "visible": mask_digest(v.mask(o)),
                                     "amodal": mask_digest(v.mask(o, "amodal"))}
                                    for o in v.objects],
                        "triples": sorted(v.triples())}))
            else:
                print(f"{split}: {len(views)} views, {sum(len(v.objects) for v in views)} "
                      f"objects, {sum(len(v.relationships) for v in views)} relationships")
    except ExportError as e:
        sys.exit(f"sg3d_dataset: {e}")


if __name__ == "__main__":
    main(sys.argv)
