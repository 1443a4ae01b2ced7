# The paper's 15 iGibson scenes and splits (../shared/maps/igibson; README there).
name: igibson
splits:
  train: [Merom_0, Beechwood_0, Benevolence_0, Ihlen_0, Pomaria_0, Wainscott_0, Rs]
  val: [Pomaria_1, Benevolence_1]
  test: [Beechwood_1, Benevolence_2, Ihlen_1, Wainscott_1, Merom_1, Pomaria_2]
