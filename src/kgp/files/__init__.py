"""The file layer every stage shares: bounded reads (:mod:`~kgp.files.reading`), the safe YAML reader
(:mod:`~kgp.files.yaml_reader`), numbers out of parsed files (:mod:`~kgp.files.numbers`), JSON numbers
(:mod:`~kgp.files.json_values`), atomic writes (:mod:`~kgp.files.atomic`) and every format's tag and key
names (:mod:`~kgp.files.formats`; the formats themselves: docs/formats.md).
"""
