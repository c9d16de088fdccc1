/* The one way a score is put together from loss terms: score = Σ w_i · L_i, the terms added in
 * the order they are given (the order is part of the result: floating-point sums are not
 * associative, and the recorded picks depend on the last bit of a score). Stage 1's structure
 * score and the fits' totals of stages 2–4 (stz_fit_add_losses) both go through it, so a new term
 * is one more t2s_loss_add where its value is known.
 *
 * The sum is kept in double and rounded to float once, by t2s_loss_value: a score that starts
 * from a float term and adds float-weighted terms gives the same float as adding them in float
 * would, except where a sum lands within half a float ulp of a rounding boundary. */
#ifndef T2S_STYLE_LOSS_TERMS_H
#define T2S_STYLE_LOSS_TERMS_H

typedef struct t2s_loss_sum {
    double total; /* a score of no terms is 0 */
} t2s_loss_sum;

/* Add weight · term. */
static inline void t2s_loss_add(t2s_loss_sum *s, double weight, double term)
{
    s->total += weight * term;
}

/* The score so far, as the float that the searches compare and the logs record. */
static inline float t2s_loss_value(const t2s_loss_sum *s) { return (float)s->total; }

#endif
