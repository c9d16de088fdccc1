/* What the base stage does per object beyond its training steps, shared with the plan's cost
 * model (plan.c), which counts the same evaluations. */
#ifndef T2S_STYLE_STAGES_STAGE_BASE_H
#define T2S_STYLE_STAGES_STAGE_BASE_H

/* Held-out views of each object's masked L_hist (at most this many; fewer when views.heldout is
 * smaller): a few views suffice for a colour distribution, and every object is evaluated twice. */
#define STZ_BASE_HELDOUT_VIEWS_MAX 8
/* Colour-only: the seeded deals of the target palette each object tries, and the views each is
 * scored on. */
#define STZ_BASE_PALETTE_DRAWS 4
#define STZ_BASE_PALETTE_SEARCH_VIEWS 4

/* The held-out views an object's L_hist is evaluated on for views.heldout = heldout_setting. */
static inline unsigned stz_base_heldout_views(int heldout_setting)
{
    return heldout_setting > 0 && heldout_setting < STZ_BASE_HELDOUT_VIEWS_MAX ? (unsigned)heldout_setting
                                                                               : STZ_BASE_HELDOUT_VIEWS_MAX;
}

#endif
