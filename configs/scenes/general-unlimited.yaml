# The layout-count curve of issue 28 (experiments/general/README.md), its last point: general.yaml's
# training split with every generator family unlimited (gen:<kind>:*, envs/generators.h): an
# episode that draws a family gets a layout no other episode has (seeds from 1,000,000 up, so
# never a validation or held-out seed). The families' weights and the val and test splits are
# general.yaml's.
name: general-unlimited
splits:
  train:
    - {scenes: [Merom_0, Beechwood_0, Benevolence_0, Ihlen_0, Pomaria_0, Wainscott_0, Rs], weight: 7}
    - {scenes: "gen:offices:*", weight: 4}
    - {scenes: "gen:corridors:*", weight: 3}
    - {scenes: "gen:caves:*", weight: 3}
    - {scenes: "gen:warehouse:*", weight: 3}
  val: [Pomaria_1, Benevolence_1, "gen:offices:900000..900001", "gen:corridors:900000..900001",
        "gen:caves:900000..900001", "gen:warehouse:900000..900001"]
  test: [Beechwood_1, Benevolence_2, Ihlen_1, Wainscott_1, Merom_1, Pomaria_2]
