<ServerManagerConfiguration>
  <ProxyGroup name="filters">
    <SourceProxy name="RBFOctreeSample" class="vtkRBFOctreeSampler" label="RBF Octree Sample">
      <Documentation short_help="Sample an RBF octree on an image."
                     long_help="Evaluates the RBF octree on a regular grid (vtkImageData).">
        Evaluates the reconstructed function of an RBF octree at every point of a regular
        grid: by default the source volume's own geometry, or other dimensions over the
        same bounds. The point array "scalars" can then be compared with the original
        (e.g. with Calculator) or rendered with ParaView's own representations.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <ProxyGroupDomain name="groups">
          <Group name="sources" />
          <Group name="filters" />
        </ProxyGroupDomain>
        <DataTypeDomain name="input_type">
          <DataType value="vtkHyperTreeGrid" />
        </DataTypeDomain>
        <Documentation>The RBF octree.</Documentation>
      </InputProperty>
      <IntVectorProperty name="Dimensions" command="SetDimensions" default_values="0 0 0"
                         number_of_elements="3">
        <Documentation>
          Output samples per axis over the source's bounds; 0 0 0 samples at the source
          volume's own points.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="Blend" command="SetBlend" default_values="8"
                         number_of_elements="1">
        <EnumerationDomain name="enum">
          <Entry text="1 sample" value="1" />
          <Entry text="4 samples" value="4" />
          <Entry text="8 samples" value="8" />
        </EnumerationDomain>
        <Documentation>Blending across neighbouring cells (paper section 4.3).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="MaximumLevel" command="SetMaximumLevel" default_values="-1"
                         number_of_elements="1" panel_visibility="advanced">
        <IntRangeDomain name="range" min="-1" max="24" />
        <Documentation>Deepest octree level used (0 = root only); -1 uses every level.</Documentation>
      </IntVectorProperty>
      <Hints>
        <ShowInMenu category="RBF Volume" />
      </Hints>
    </SourceProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
