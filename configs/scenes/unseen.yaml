# Held-out layouts (issue 28): never in any training or validation split. A generator family
# that no preset trains on (gen:halls, seeds 0-9) and a real building, the Willow Garage office
# (../shared/maps/ros/willow; paths resolve from the repository root). The test split is all.
name: unseen
splits:
  test: ["gen:halls:0..9", ../shared/maps/ros/willow/willow.yaml]
