# The layout-count curve of issue 28 (experiments/general/README.md): general.yaml's training
# split cut to 51 layouts, the families' weights and the val and test splits unchanged.
# The 7 iGibson training houses beside seeds 0..10 of each of the four generator families.
name: general-51
splits:
  train:
    - {scenes: [Merom_0, Beechwood_0, Benevolence_0, Ihlen_0, Pomaria_0, Wainscott_0, Rs], weight: 7}
    - {scenes: "gen:offices:0..10", weight: 4}
    - {scenes: "gen:corridors:0..10", weight: 3}
    - {scenes: "gen:caves:0..10", weight: 3}
    - {scenes: "gen:warehouse:0..10", weight: 3}
  val: [Pomaria_1, Benevolence_1, "gen:offices:900000..900001", "gen:corridors:900000..900001",
        "gen:caves:900000..900001", "gen:warehouse:900000..900001"]
  test: [Beechwood_1, Benevolence_2, Ihlen_1, Wainscott_1, Merom_1, Pomaria_2]
