# The paper's image combinations (Table "combinations"), a native-only one and two range-only
# ones for recordings without a signal channel. Image kinds: rng, sig, rng_2r, sig_2r, sig_c, sig_2r_c.
combos:
  comb_0: [rng, sig, sig_2r]
  comb_1: [rng, sig, sig_c]
  comb_2: [rng, sig, sig_2r_c]
  comb_3: [rng, sig, sig_c, sig_2r, sig_2r_c]
  comb_4: [rng, rng_2r, sig, sig_c, sig_2r, sig_2r_c]
  comb_5: [rng, rng_2r, sig_2r, sig_2r_c]
  comb_6: [rng, rng_2r, sig, sig_2r_c]
  rng_sig: [rng, sig]      # native images only (runs without SR / colorization models)
  rng_only: [rng]          # range-only ones for recordings without a signal channel
  rng_rng2r: [rng, rng_2r]
