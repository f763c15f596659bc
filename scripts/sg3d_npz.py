#!/usr/bin/env python3
# The 3D Scene Graph release's annotation file (3DSceneGraph_<model>.npz) for sg3d
# (docs/DATASETS.md). The file is a numpy archive whose 'output' entry is a pickled dict
# {building, room, object, camera, panorama}; only numpy can read it, so sg3d runs this
# script (embedded in the binary) with Debian's python3-numpy.
#
#   sg3d_npz.py read NPZ OUT_DIR   writes OUT_DIR/objects.txt and OUT_DIR/rooms.txt (one line
#                                  per mesh face: "name<TAB>class" or "-") and
#                                  OUT_DIR/annotation.json (building, rooms, objects, cameras)
#   sg3d_npz.py write IN.json NPZ  writes an annotation file with the release's structure
#                                  (synthetic buildings in the Gibson layout, tests)
#
# Errors go to stderr as one line naming the file and the key, exit status 2.
#
# The 'output' entry is a pickle, and a pickle can name any function to call: it is read with an
# unpickler that admits only the numpy and builtin types the release's files are made of
# (SAFE_GLOBALS) and refuses anything else, naming it, before anything runs. sg3d runs this
# script with python3 -I: no PYTHON* variables, no user site, not its own folder on the path.
import json
import pickle
import sys
import zipfile

import numpy as np

# (module, name) pairs a 3D Scene Graph annotation's pickle may name: numpy arrays, dtypes and
# scalars (numpy 1 and 2 spell the module differently), bytes as Python 3 pickles them, and
# plain containers. Nothing here runs code chosen by the file.
SAFE_GLOBALS = {
    ("numpy.core.multiarray", "_reconstruct"), ("numpy._core.multiarray", "_reconstruct"),
    ("numpy.core.multiarray", "scalar"), ("numpy._core.multiarray", "scalar"),
    ("numpy.core.numeric", "_frombuffer"), ("numpy._core.numeric", "_frombuffer"),
    ("numpy", "ndarray"), ("numpy", "dtype"),
    ("_codecs", "encode"),
    ("builtins", "set"), ("builtins", "frozenset"), ("builtins", "complex"),
    ("collections", "OrderedDict"),
}


class RestrictedUnpickler(pickle.Unpickler):
    def find_class(self, module, name):
        if (module, name) in SAFE_GLOBALS:
            return super().find_class(module, name)
        raise pickle.UnpicklingError(
            "refused to load %s.%s: a 3D Scene Graph annotation holds only numpy arrays, "
            "numbers, strings, lists and dicts" % (module, name))


def load_output(npz_path):
    """The 'output' entry of the archive, unpickled with RestrictedUnpickler."""
    try:
        archive = zipfile.ZipFile(npz_path)
    except Exception as e:  # not a zip, truncated
        fail(npz_path, "not a numpy archive: %s" % e)
    with archive:
        if "output.npy" not in archive.namelist():
            fail(npz_path, "no 'output' entry (expected the release's dict under 'output')")
        with archive.open("output.npy") as f:
            try:
                version = np.lib.format.read_magic(f)
                header = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                          else np.lib.format.read_array_header_2_0)
                shape, fortran, dtype = header(f)
            except Exception as e:
                fail(npz_path, "'output' is not a numpy array: %s" % e)
            if not dtype.hasobject:
                fail(npz_path, "'output' holds a %s array, expected a pickled dict" % dtype)
            try:
                value = RestrictedUnpickler(f, encoding="ASCII").load()
            except pickle.UnpicklingError as e:
                fail(npz_path, "'output': %s" % e)
            except Exception as e:
                fail(npz_path, "'output' does not hold a pickled dict: %s" % e)
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value.item()
    return value


def fail(path, message):
    sys.stderr.write("%s: %s\n" % (path, message))
    sys.exit(2)


def text(value):
    # Strings come back as str, numpy str_ or bytes depending on the numpy that wrote them.
    if value is None:
        return None
    if isinstance(value, bytes):
        value = value.decode("utf-8", "replace")
    value = str(value).strip()
    return value if value and value != "None" else None


def plain(value):
    # JSON for the attributes sg3d keeps: numbers, strings, lists of them.
    if value is None:
        return None
    if isinstance(value, np.ndarray):
        return [plain(v) for v in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return f if np.isfinite(f) else None
    if isinstance(value, (int, bool)):
        return value
    return text(value)


def segmentation(building, key, path):
    if key not in building:
        fail(path, "output['building']['%s']: missing (a 3D Scene Graph annotation has it)" % key)
    seg = np.asarray(building[key])
    if seg.ndim == 2 and seg.shape[1] == 1:
        seg = seg[:, 0]
    if seg.ndim != 1:
        fail(path, "output['building']['%s']: expected one value per face, got shape %s"
             % (key, seg.shape))
    if not np.all(np.isfinite(seg)) or np.any(seg < 0) or np.any(seg != np.round(seg)):
        fail(path, "output['building']['%s']: expected non-negative integer ids" % key)
    return seg.astype(np.int64)


def read(npz_path, out_dir):
    data = load_output(npz_path)
    if not isinstance(data, dict):
        fail(npz_path, "'output' holds %s, expected a dict" % type(data).__name__)
    for key in ("building", "room", "object"):
        if key not in data or not isinstance(data[key], dict):
            fail(npz_path, "output['%s']: missing or not a dict" % key)
    building = data["building"]
    objects = segmentation(building, "object_inst_segmentation", npz_path)
    rooms = segmentation(building, "room_inst_segmentation", npz_path)
    if len(objects) != len(rooms):
        fail(npz_path, "object_inst_segmentation has %d faces, room_inst_segmentation %d"
             % (len(objects), len(rooms)))

    def entry(layer, ident):
        for key in (ident, int(ident), float(ident)):
            if key in data[layer]:
                return data[layer][key]
        fail(npz_path, "output['%s'][%d]: missing, but faces carry id %d" % (layer, ident, ident))

    annotation = {"building": {}, "rooms": [], "objects": [], "cameras": []}
    for key in ("name", "function", "gibson_split", "num_floors", "floor_area", "volume"):
        if key in building:
            annotation["building"][key] = plain(building[key])
    room_category = {}
    for ident in sorted(set(rooms.tolist()) - {0}):
        r = entry("room", ident)
        category = text(r.get("scene_category"))
        room_category[ident] = category
        annotation["rooms"].append({"id": ident, "scene_category": category,
                                    "floor_number": plain(r.get("floor_number"))})
    object_class = {}
    for ident in sorted(set(objects.tolist()) - {0}):
        o = entry("object", ident)
        cls = text(o.get("class_"))
        if cls is None:
            fail(npz_path, "output['object'][%d]['class_']: missing" % ident)
        object_class[ident] = cls
        annotation["objects"].append({
            "id": ident, "class": cls, "parent_room": plain(o.get("parent_room")),
            "material": plain(o.get("material")),
            "visual_texture": plain(o.get("visual_texture")),
            "tactile_texture": plain(o.get("tactile_texture"))})
    for ident, c in sorted(data.get("camera", {}).items(), key=lambda kv: float(kv[0])):
        annotation["cameras"].append({"id": plain(ident), "name": text(c.get("name")),
                                      "parent_room": plain(c.get("parent_room"))})

    with open(out_dir + "/objects.txt", "w") as f:
        f.write("".join("-\n" if o == 0 else "object_%d\t%s\n" % (o, object_class[o])
                        for o in objects.tolist()))
    with open(out_dir + "/rooms.txt", "w") as f:
        lines = []
        for r in rooms.tolist():
            if r == 0:
                lines.append("-\n")
            elif room_category[r] is None:
                lines.append("room_%d\n" % r)
            else:
                lines.append("room_%d\t%s\n" % (r, room_category[r]))
        f.write("".join(lines))
    with open(out_dir + "/annotation.json", "w") as f:
        json.dump(annotation, f)


def occupancy(cells, lo, voxel, res):
    """Per cell of the release's grid (voxel_centers' order, numpy's "ij" meshgrid), the id of
    a node with a voxel of the truth's finer grid inside it (0: none; the last one listed where
    several share a cell). `cells` holds [id, x, y, z] centres of those voxels."""
    out = np.zeros((int(np.prod(res)), 1), dtype=np.int64)
    for node, x, y, z in cells:
        i, j, k = (int(np.floor((c - lo[a]) / voxel)) for a, c in enumerate((x, y, z)))
        if 0 <= i < res[0] and 0 <= j < res[1] and 0 <= k < res[2]:
            out[(i * res[1] + j) * res[2] + k, 0] = node
    return out


def write(json_path, npz_path):
    with open(json_path) as f:
        spec = json.load(f)
    # Integer ids: load.py keys its objects and rooms by np.unique of these arrays.
    faces_object = np.asarray(spec["object_of_face"], dtype=np.int64).reshape(-1, 1)
    faces_room = np.asarray(spec["room_of_face"], dtype=np.int64).reshape(-1, 1)
    lo = np.asarray(spec["bounds"][0], dtype=np.float64)
    hi = np.asarray(spec["bounds"][1], dtype=np.float64)
    voxel = 0.5
    res = np.maximum(np.ceil((hi - lo) / voxel), 1).astype(int)
    axes = [lo[i] + voxel * (np.arange(res[i]) + 0.5) for i in range(3)]
    centers = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    b = spec["building"]
    building = {
        "floor_area": b.get("floor_area"), "function": b.get("function"),
        "gibson_split": "tiny", "id": 1, "name": b["name"],
        "num_cameras": len(spec["cameras"]), "num_floors": b.get("num_floors", 1),
        "num_objects": len(spec["objects"]), "num_rooms": len(spec["rooms"]),
        "reference_point": np.zeros(3), "size": hi - lo, "volume": float(np.prod(hi - lo)),
        "voxel_centers": centers, "voxel_size": voxel, "voxel_resolution": res,
        "object_inst_segmentation": faces_object, "room_inst_segmentation": faces_room,
        "object_voxel_occupancy": occupancy(spec.get("object_voxels", []), lo, voxel, res),
        "room_voxel_occupancy": occupancy(spec.get("room_voxels", []), lo, voxel, res),
    }
    rooms = {}
    for r in spec["rooms"]:
        rooms[r["id"]] = {
            "floor_area": r.get("floor_area"), "floor_number": r.get("floor_number", "A"),
            "id": r["id"], "location": np.asarray(r["location"]), "scene_category":
            r.get("scene_category"), "size": np.asarray(r["size"]), "volume": r.get("volume"),
            "parent_building": 1}
    objects = {}
    for o in spec["objects"]:
        objects[o["id"]] = {
            "action_affordance": o.get("action_affordance", []), "floor_area": o.get("floor_area"),
            "surface_coverage": o.get("surface_coverage"), "class_": o["class"],
            "id": o["id"], "location": np.asarray(o["location"]),
            "material": o.get("material", []), "size": np.asarray(o["size"]),
            "tactile_texture": o.get("tactile_texture"),
            "visual_texture": o.get("visual_texture"), "volume": o.get("volume"),
            "parent_room": o.get("parent_room")}
    cameras = {}
    for c in spec["cameras"]:
        cameras[c["id"]] = {
            "name": c["name"], "id": c["id"], "FOV": np.pi / 2,
            "location": np.asarray(c["location"]), "rotation": np.asarray(c["rotation"]),
            "modality": "RGB", "resolution": np.asarray(c["resolution"]),
            "parent_room": c.get("parent_room")}
    data = {"building": building, "room": rooms, "object": objects, "camera": cameras,
            "panorama": {}}
    target = npz_path[:-4] if npz_path.endswith(".npz") else npz_path
    np.savez_compressed(target, output=data)


def main(argv):
    if len(argv) == 4 and argv[1] == "read":
        read(argv[2], argv[3])
    elif len(argv) == 4 and argv[1] == "write":
        write(argv[2], argv[3])
    else:
        sys.stderr.write("usage: sg3d_npz.py read NPZ OUT_DIR | write IN.json OUT.npz\n")
        sys.exit(1)


if __name__ == "__main__":
    main(sys.argv)
