# The training layouts of configs/train/general.yaml (issue 28): the paper's 7 iGibson training
# houses beside 400 generated layouts of four families (envs/generators.h). A group's weight is
# shared among its maps, so the houses are drawn in 7 of 20 episodes and each generator family
# in 3 or 4. `gen:halls` and the real buildings of configs/scenes/unseen.yaml are in no split
# here: they are held out. Validation layouts are disjoint from every training and test layout
# (other seeds, the iGibson val houses); the test split is Table I's.
name: general
splits:
  train:
    - {scenes: [Merom_0, Beechwood_0, Benevolence_0, Ihlen_0, Pomaria_0, Wainscott_0, Rs], weight: 7}
    - {scenes: "gen:offices:0..99", weight: 4}
    - {scenes: "gen:corridors:0..99", weight: 3}
    - {scenes: "gen:caves:0..99", weight: 3}
    - {scenes: "gen:warehouse:0..99", weight: 3}
  val: [Pomaria_1, Benevolence_1, "gen:offices:900000..900001", "gen:corridors:900000..900001",
        "gen:caves:900000..900001", "gen:warehouse:900000..900001"]
  test: [Beechwood_1, Benevolence_2, Ihlen_1, Wainscott_1, Merom_1, Pomaria_2]
