# schema/ holds the formats: SQL DDL for the catalog, JSON Schemas, and their versions. The
# library embeds them as strings so that every module sees one copy.
cryoatlas_module(schema
    catalog_schema.cpp
)
