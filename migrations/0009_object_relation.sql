-- Migration 9: the object pairs as people read them (docs/QUERY.md). object_pair holds one row
-- per unordered pair (a < b) with ratios a / b; object_relation holds one row per direction,
-- the subject first, ratios subject / object, so that "what is within 1 m of the bed, in its
-- room" is one WHERE:
--   SELECT o.class, r.surface_distance FROM object b JOIN object_relation r ON r.subject = b.id
--   JOIN object o ON o.id = r.object WHERE b.class = 'bed' AND r.same_room
--   AND r.surface_distance < 1;
CREATE VIEW object_relation AS
SELECT object_a AS subject, object_b AS object, same_room_id, same_room_id IS NOT NULL AS same_room,
       surface_distance, volume_ratio, size_x_ratio, size_y_ratio, size_z_ratio,
       floor_area_ratio
FROM object_pair
UNION ALL
SELECT object_b, object_a, same_room_id, same_room_id IS NOT NULL, surface_distance,
       1.0 / volume_ratio, 1.0 / size_x_ratio, 1.0 / size_y_ratio, 1.0 / size_z_ratio,
       1.0 / floor_area_ratio
FROM object_pair;
