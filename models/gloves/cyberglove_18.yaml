# Default calibration of an 18-sensor CyberGlove-style glove (app/human/glove.py): angle_rad = gain * (raw - offset).
# raw: sensor counts, 0-255 as a real CyberGlove gives; gain: rad per count; offset: counts at the model's zero
# angle (flat open hand, rest splay). Each gain makes 0..255 span that joint's range in app/human/hand_model.py
# (degrees below); a real glove needs its own per-user calibration. Order = glove.SENSORS.
gain:
  - 0.00547554275135476    #  0 thumb_rotation   -> thumb_cmc_abd   -20..60 deg
  - 0.004448878485475742   #  1 thumb_mcp        -> thumb_mcp       -10..55 deg
  - 0.006502207017233777   #  2 thumb_ip         -> thumb_ip        -15..80 deg
  - -0.004791099907435414  #  3 thumb_index_abd  -> thumb_cmc_flex  50..-20 deg (negative: a wider gap is less flexion)
  - 0.006159985595274104   #  4 index_mcp        -> index_mcp         0..90 deg
  - 0.007528871283112794   #  5 index_pip        -> index_pip         0..110 deg (DIP by couple)
  - 0.006159985595274104   #  6 middle_mcp       -> middle_mcp        0..90 deg
  - 0.007528871283112794   #  7 middle_pip       -> middle_pip        0..110 deg
  - 0.00273777137567738    #  8 middle_index_abd -> index_abd       -20..20 deg (middle_abd = 0)
  - 0.006159985595274104   #  9 ring_mcp         -> ring_mcp          0..90 deg
  - 0.007528871283112794   # 10 ring_pip         -> ring_pip          0..110 deg
  - 0.00273777137567738    # 11 ring_middle_abd  -> -ring_abd       -20..20 deg
  - 0.006159985595274104   # 12 little_mcp       -> little_mcp        0..90 deg
  - 0.007528871283112794   # 13 little_pip       -> little_pip        0..110 deg
  - 0.00273777137567738    # 14 little_ring_abd  -> ring_abd - little_abd  -20..20 deg
  - 0.00273777137567738    # 15 palm_arch        (no model joint)     0..40 deg
  - 0.010266642658790175   # 16 wrist_flexion    (no model joint)   -70..80 deg (extension..flexion, AAOS)
  - 0.0034222142195967247  # 17 wrist_abduction  (no model joint)   -30..20 deg (ulnar..radial, AAOS)
offset:
  - 63.75                  #  0 thumb_rotation: 20 of 80 deg above the lower limit
  - 39.230769230769226     #  1 thumb_mcp: 10 of 65 deg
  - 40.263157894736835     #  2 thumb_ip: 15 of 95 deg
  - 182.14285714285714     #  3 thumb_index_abd: 50 of 70 deg (counted from the upper limit, negative gain)
  - 0.0                    #  4 index_mcp
  - 0.0                    #  5 index_pip
  - 0.0                    #  6 middle_mcp
  - 0.0                    #  7 middle_pip
  - 127.5                  #  8 middle_index_abd: mid-range
  - 0.0                    #  9 ring_mcp
  - 0.0                    # 10 ring_pip
  - 127.5                  # 11 ring_middle_abd
  - 0.0                    # 12 little_mcp
  - 0.0                    # 13 little_pip
  - 127.5                  # 14 little_ring_abd
  - 0.0                    # 15 palm_arch
  - 119.0                  # 16 wrist_flexion: 70 of 150 deg
  - 153.0                  # 17 wrist_abduction: 30 of 50 deg
