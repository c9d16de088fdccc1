/* Roughness and metallic of an object's parts from what the file calls them (its material,
 * mesh, node or group names) and, where it calls them nothing we know, from the object's
 * class: the tables part_materials.def and part_classes.def (docs/pbr.md, "Objects"). */
#ifndef T2S_STYLE_MATERIALS_PART_MATERIAL_H
#define T2S_STYLE_MATERIALS_PART_MATERIAL_H

#include <stdint.h>

/* a class in no row of part_classes.def (what user textures get too) */
#define T2S_PART_DEFAULT_ROUGHNESS 0.6f

typedef enum t2s_partmat_id {
#define T2S_PART_MATERIAL(id, rough, metal, words) T2S_PARTMAT_##id,
#include "style/materials/part_materials.def"
#undef T2S_PART_MATERIAL
    T2S_PARTMAT_COUNT
} t2s_partmat_id;

typedef struct t2s_partmat {
    const char *name;        /* the row's id: "wood" */
    float roughness, metallic;
    const char *words;
} t2s_partmat;

/* Row i of part_materials.def (i < T2S_PARTMAT_COUNT). */
const t2s_partmat *t2s_partmat_row(int i);
/* The material a name says (its first word that begins with one of a row's words), or -1.
 * NULL or "" say nothing. */
int t2s_partmat_of_name(const char *name);
/* The class default (part_classes.def), or -1 when the class is in no row. */
int t2s_partmat_of_class(const char *cls);

typedef enum t2s_partmat_from { T2S_PARTMAT_FROM_NAME, T2S_PARTMAT_FROM_CLASS, T2S_PARTMAT_FROM_DEFAULT } t2s_partmat_from;

typedef struct t2s_partmat_pick {
    int material;            /* row, or -1 (the default) */
    float roughness, metallic;
    t2s_partmat_from from;
} t2s_partmat_pick;

/* A part's values: the first of its names (in the order given: the most specific first) that
 * says a material, else its class's default, else T2S_PART_DEFAULT_ROUGHNESS and metallic 0. */
t2s_partmat_pick t2s_partmat_pick_for(const char *cls, const char *const *names, uint32_t n_names);
const char *t2s_partmat_from_name(t2s_partmat_from from);

#endif
