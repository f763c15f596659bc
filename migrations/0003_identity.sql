-- Migration 3: the file says whose it is. PRAGMA application_id (the 32-bit integer at offset
-- 68 of the SQLite header) becomes 0x53473344, "SG3D" in ASCII; every sg3d command refuses a
-- database with another one. Databases of schema 1 or 2, written before the identity existed,
-- are adopted here once their own tables show they are sg3d's (db/database.cc).
PRAGMA application_id = 1397175108;
