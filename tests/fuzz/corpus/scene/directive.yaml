%YAML 1.2
---
name: "béton"
container: {diameter: 3, height: 2}
tamping:
  blows: 2
