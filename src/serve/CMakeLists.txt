# Debian's cpp-httplib is a compiled library built with OpenSSL, zlib and brotli: its
# pkg-config file gives the matching definitions.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
add_library(sg3d_serve STATIC serve.cc)
target_link_libraries(sg3d_serve PUBLIC sg3d_plot sg3d_query sg3d_framing sg3d_pipeline sg3d_db
                      PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json Threads::Threads)
sg3d_embed_sql(TARGET sg3d_serve HEADER serve_sql FILES serve.sql)
# The page, its script and its style, embedded whole (each becomes one constant).
sg3d_embed_sql(TARGET sg3d_serve HEADER serve_web FILES web/index.html web/app.js web/style.css)
