# A straight beam, long enough for 60 s at 80 km/h after settling.
layout: straight
length_m: 3000.0
beam_width_m: 0.85        # [S] Chongqing "Large" type beam 850 mm x 1500 mm (Hitachi Monorail)
beam_height_m: 1.5        # [S]
sample_spacing_m: 0.25
