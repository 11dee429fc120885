"""ESI-Bench's taxonomy: its 10 categories and 29 subcategories, in ESI-Bench's order and with its
exact names (the index files' ``per_type_targets``); tables follow this order."""

from __future__ import annotations

ESI_TAXONOMY: dict[str, tuple[str, ...]] = {
    "Action Sequencing": ("Action Order Inference",),
    "Cognitive Mapping": ("Connectivity", "Long-Term Navigation", "Regional Boundary", "Traversable Passage"),
    "Enumerative Perception": (
        "Category Ambiguity",
        "Counting w Occlusion",
        "Illumination Variability",
        "Merged Observation",
        "Spatial Segmentation",
        "Structural Enclosure",
    ),
    "Metric Comparison": ("Dimensional Size", "Spatial Distance"),
    "Perceptual Grounding": ("Material Transparency", "Partial Occlusion", "View Hallucination"),
    "Physical Dynamics": ("Inclined Plane", "Stacking & Stability"),
    "Physical Structure": ("Deformable", "Liquid Volume", "Rigid Containment"),
    "Spatial Relations": ("Geometric Configuration", "Linear Alignment", "Physical Contact"),
    "Specular Reflection": ("Correspondence", "Reflection Authoring", "Spatial Relations"),
    "Temporal Understanding": ("Agent Observation", "Unobserved Change"),
}
