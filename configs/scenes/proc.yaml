# Generated floor plans (proc:<seed>[:<size_m>]): runs anywhere, no map files needed.
# Disjoint seeds per split, sizes comparable to the iGibson scenes.
name: proc
splits:
  train: ["proc:101:20", "proc:102:24", "proc:103:16", "proc:104:28", "proc:105:20", "proc:106:24", "proc:107:18"]
  val: ["proc:201:20", "proc:202:24"]
  test: ["proc:301:20", "proc:302:24", "proc:303:18", "proc:304:28", "proc:305:22", "proc:306:20"]
