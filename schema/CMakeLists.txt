# schema/ holds the formats: SQL DDL for the catalog, JSON Schemas, and their versions. The JSON
# Schema files are embedded into the library as strings at build time, so there is one copy.
set(_embedded ${CMAKE_CURRENT_BINARY_DIR}/embedded_schemas.cpp)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/recipe.schema.json CRYOATLAS_RECIPE_SCHEMA)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/recipe-1.schema.json CRYOATLAS_RECIPE1_SCHEMA)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/entry.schema.json CRYOATLAS_ENTRY_SCHEMA)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/scene.schema.json CRYOATLAS_SCENE_SCHEMA)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/api.schema.json CRYOATLAS_API_SCHEMA)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/path.schema.json CRYOATLAS_PATH_SCHEMA)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/embedded_schemas.cpp.in ${_embedded} @ONLY)
cryoatlas_module(schema
    catalog_schema.cpp
    recipe_migration.cpp
    recipe_migration.h
    json_schemas.h
    ${_embedded}
)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS recipe.schema.json recipe-1.schema.json entry.schema.json
    scene.schema.json api.schema.json path.schema.json)
target_link_libraries(cryoatlas_schema PUBLIC nlohmann_json::nlohmann_json)
