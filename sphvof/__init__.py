"""sphvof: free-surface hydraulics with SPH and interFoam (VOF) on one scene, compared."""
