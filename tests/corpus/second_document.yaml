# corpus: two documents
seed: 7
---
seed: 8
