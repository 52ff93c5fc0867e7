# crater study: the varied keys and one run folder per combination;
# every run is base.yaml (the resolved scene) with its values set.
name: paper-study
vary:
  breakage.enabled: [false, true]
  tamping.drop_height: [2, 4, 6, 8, 10]
runs:
  - breakage.enabled-false_tamping.drop_height-2
  - breakage.enabled-false_tamping.drop_height-4
  - breakage.enabled-false_tamping.drop_height-6
  - breakage.enabled-false_tamping.drop_height-8
  - breakage.enabled-false_tamping.drop_height-10
  - breakage.enabled-true_tamping.drop_height-2
  - breakage.enabled-true_tamping.drop_height-4
  - breakage.enabled-true_tamping.drop_height-6
  - breakage.enabled-true_tamping.drop_height-8
  - breakage.enabled-true_tamping.drop_height-10
