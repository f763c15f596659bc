add_library(sg3d_catalog STATIC catalog.cc)
target_link_libraries(sg3d_catalog PUBLIC sg3d_db PRIVATE sg3d_util)
sg3d_embed_sql(TARGET sg3d_catalog HEADER catalog_sql FILES catalog.sql)
