-- Migration 10: support, containment and boxes (docs/QUERY.md). The relations stage now says,
-- per object pair, whether one rests on the other (its bottom within a few centimetres of the
-- other's top, over it in plan) or lies inside it (its box within the other's), and keeps every
-- object's and room's axis-aligned box in SQLite's R*Tree, so that "what is in this box" and
-- "what is within 2 m of the bed" are index lookups.
ALTER TABLE object_pair ADD COLUMN support TEXT CHECK (support IN ('a_on_b', 'b_on_a'));
ALTER TABLE object_pair ADD COLUMN support_gap REAL;
ALTER TABLE object_pair ADD COLUMN containment TEXT CHECK (containment IN ('a_in_b', 'b_in_a'));

DROP VIEW object_relation;
CREATE VIEW object_relation AS
SELECT object_a AS subject, object_b AS object, same_room_id, same_room_id IS NOT NULL AS same_room,
       surface_distance, volume_ratio, size_x_ratio, size_y_ratio, size_z_ratio,
       floor_area_ratio, support IS 'a_on_b' AS on_object, support IS 'b_on_a' AS supports,
       support_gap, containment IS 'a_in_b' AS inside, containment IS 'b_in_a' AS contains
FROM object_pair
UNION ALL
SELECT object_b, object_a, same_room_id, same_room_id IS NOT NULL, surface_distance,
       1.0 / volume_ratio, 1.0 / size_x_ratio, 1.0 / size_y_ratio, 1.0 / size_z_ratio,
       1.0 / floor_area_ratio, support IS 'b_on_a', support IS 'a_on_b', support_gap,
       containment IS 'b_in_a', containment IS 'a_in_b'
FROM object_pair;

-- The camera-independent relations as (subject, predicate, object, value) triples, both
-- directions: what spatial_relation(camera) adds to the camera's own predicates.
CREATE VIEW object_predicate AS
SELECT subject, 'in same room' AS predicate, object, same_room_id AS value
  FROM object_relation WHERE same_room
UNION ALL
SELECT subject, 'larger than', object, volume_ratio FROM object_relation WHERE volume_ratio > 1
UNION ALL
SELECT subject, 'smaller than', object, volume_ratio FROM object_relation WHERE volume_ratio < 1
UNION ALL
SELECT subject, 'on', object, support_gap FROM object_relation WHERE on_object
UNION ALL
SELECT subject, 'supports', object, support_gap FROM object_relation WHERE supports
UNION ALL
SELECT subject, 'inside', object, NULL FROM object_relation WHERE inside
UNION ALL
SELECT subject, 'contains', object, NULL FROM object_relation WHERE contains;

-- Axis-aligned boxes of the objects' and rooms' faces, world frame, m (the relations stage).
-- R*Tree stores 32-bit floats rounded outward, so a box never shrinks.
CREATE VIRTUAL TABLE object_box USING rtree(id, min_x, max_x, min_y, max_y, min_z, max_z);
CREATE VIRTUAL TABLE room_box USING rtree(id, min_x, max_x, min_y, max_y, min_z, max_z);
