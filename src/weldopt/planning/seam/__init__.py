"""The seam room: one seam's joint path (IK branches, the NLP), its speed and timeline."""
