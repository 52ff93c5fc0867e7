# Starts from a saved packing; the path is relative to this file's folder.
particles:
  file: packing.csv
