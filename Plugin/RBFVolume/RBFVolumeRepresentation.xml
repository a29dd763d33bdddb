<ServerManagerConfiguration>
  <ProxyGroup name="representations">
    <RepresentationProxy name="RBFVolumeRepresentation"
                         class="vtkRBFVolumeRepresentation"
                         processes="client|renderserver|dataserver"
                         si_class="vtkSIProxy">
      <Documentation short_help="Ray cast the RBF octree.">
        Draws the octree of RBFs (the vtkHyperTreeGrid made by "RBF Octree Fit" or read
        from a .rbf file) by ray casting the reconstructed function with
        vtkRBFVolumeMapper. Colour and opacity come from the colour-map and opacity editors.
      </Documentation>
      <InputProperty command="SetInputConnection" name="Input">
        <DataTypeDomain composite_data_supported="1" name="input_type">
          <DataType value="vtkHyperTreeGrid" />
          <!-- What vtkRBFParallelOctreeReader gives a rank: one or more pieces. -->
          <DataType value="vtkPartitionedDataSet" child_match="all">
            <DataType value="vtkHyperTreeGrid" />
          </DataType>
        </DataTypeDomain>
        <InputArrayDomain attribute_type="any" name="input_array_any" optional="1" />
        <Documentation>The RBF octree, or this rank's pieces of a split one.</Documentation>
      </InputProperty>
      <IntVectorProperty command="SetVisibility" default_values="1" name="Visibility"
                         number_of_elements="1">
        <BooleanDomain name="bool" />
      </IntVectorProperty>
      <IntVectorProperty command="SetForceUseCache" default_values="0" is_internal="1"
                         name="ForceUseCache" number_of_elements="1">
        <BooleanDomain name="bool" />
      </IntVectorProperty>
      <DoubleVectorProperty command="SetForcedCacheKey" default_values="none" is_internal="1"
                            name="ForcedCacheKey" number_of_elements="1">
        <DoubleRangeDomain name="range" />
      </DoubleVectorProperty>
      <StringVectorProperty command="SetInputArrayToProcess" element_types="0 0 0 0 2"
                            name="ColorArrayName" no_custom_default="1" number_of_elements="5">
        <RepresentedArrayListDomain name="array_list" input_domain_name="input_array_any">
          <RequiredProperties>
            <Property function="Input" name="Input" />
          </RequiredProperties>
        </RepresentedArrayListDomain>
        <Documentation>
          The array whose colour map (and its range) is used. The volume maps the
          reconstructed function through it, whichever array is chosen. The menu offers the
          fitted array under its own name (e.g. RTData, a point array with the fit's value
          range over all ranks); the cell arrays Minimum / Maximum span the function's range.
        </Documentation>
      </StringVectorProperty>
      <ProxyProperty command="SetColor" name="LookupTable">
        <ProxyGroupDomain name="groups">
          <Group name="lookup_tables" />
        </ProxyGroupDomain>
        <Documentation>Colour transfer function (the colour-map editor's).</Documentation>
      </ProxyProperty>
      <ProxyProperty command="SetScalarOpacity" name="ScalarOpacityFunction">
        <ProxyGroupDomain name="groups">
          <Group name="piecewise_functions" />
        </ProxyGroupDomain>
        <Documentation>Opacity transfer function (the opacity editor's).</Documentation>
      </ProxyProperty>
      <ProxyProperty command="SetGradientOpacityFunction" name="GradientOpacityFunction">
        <ProxyGroupDomain name="groups">
          <Group name="piecewise_functions" />
        </ProxyGroupDomain>
        <Documentation>
          Gradient opacity: with UseGradientOpacity on, each composite sample's opacity is
          multiplied by this function of the reconstruction's gradient magnitude (scalar
          units per average voxel spacing, as in VTK's ray casters). From Python, e.g.
          rep.GradientOpacityFunction = CreatePiecewiseFunction(
            Points=[0, 0, 0.5, 0, 400, 1, 0.5, 0]).
        </Documentation>
      </ProxyProperty>
      <IntVectorProperty command="SetUseGradientOpacity" default_values="0"
                         name="UseGradientOpacity" number_of_elements="1">
        <BooleanDomain name="bool" />
        <Documentation>Apply GradientOpacityFunction (composite blend mode only).</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty command="SetScalarOpacityUnitDistance" default_values="1"
                            name="ScalarOpacityUnitDistance" number_of_elements="1">
        <DoubleRangeDomain name="range" min="0" />
        <Documentation>
          World distance over which the opacity of the transfer function accumulates
          (opacity is corrected for the actual step size).
        </Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty command="SetMapScalars" default_values="1" name="MapScalars"
                         number_of_elements="1">
        <BooleanDomain name="bool" />
      </IntVectorProperty>
      <DoubleVectorProperty command="SetAmbient" default_values="0" name="Ambient"
                            number_of_elements="1">
        <DoubleRangeDomain max="1" min="0" name="range" />
      </DoubleVectorProperty>
      <DoubleVectorProperty command="SetDiffuse" default_values="1" name="Diffuse"
                            number_of_elements="1">
        <DoubleRangeDomain max="1" min="0" name="range" />
      </DoubleVectorProperty>
      <DoubleVectorProperty command="SetSpecular" default_values="0" name="Specular"
                            number_of_elements="1">
        <DoubleRangeDomain max="1" min="0" name="range" />
      </DoubleVectorProperty>
      <DoubleVectorProperty command="SetSpecularPower" default_values="100"
                            name="SpecularPower" number_of_elements="1">
        <DoubleRangeDomain max="100" min="0" name="range" />
      </DoubleVectorProperty>
      <IntVectorProperty command="SetShade" default_values="0" name="Shade"
                         number_of_elements="1">
        <BooleanDomain name="bool" />
        <Documentation>
          Shade with the analytic gradient of the RBF sum (Ambient, Diffuse, Specular,
          SpecularPower).
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty command="SetBlendMode" default_values="0" name="BlendMode"
                         number_of_elements="1">
        <EnumerationDomain name="enum">
          <Entry text="Composite" value="0" />
          <Entry text="Maximum Intensity" value="1" />
          <Entry text="Minimum Intensity" value="2" />
          <Entry text="Isosurface" value="5" />
        </EnumerationDomain>
        <Documentation>How samples along a ray are combined (vtkVolumeMapper blend modes).</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="IsosurfaceValues" command="SetIsosurfaceValue"
                            number_of_elements="0" number_of_elements_per_command="1"
                            repeat_command="1" set_number_command="SetNumberOfIsosurfaces"
                            use_index="1">
        <Documentation>Iso values for the Isosurface blend mode.</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="BlendMode" value="5" />
        </Hints>
      </DoubleVectorProperty>
      <IntVectorProperty command="SetBackend" default_values="0" name="RBFBackend"
                         label="Backend" number_of_elements="1">
        <EnumerationDomain name="enum">
          <Entry text="Auto" value="0" />
          <Entry text="CPU (OpenMP)" value="1" />
          <Entry text="CUDA" value="2" />
        </EnumerationDomain>
        <Documentation>
          Where the rays are cast. Auto uses CUDA when built with it and a GPU is usable,
          else the CPU; CUDA without a usable GPU warns once and uses the CPU.
        </Documentation>
      </IntVectorProperty>
      <StringVectorProperty command="GetLastBackendUsed" information_only="1"
                            name="RBFBackendUsed" number_of_elements="1">
        <Documentation>The backend that drew the last frame.</Documentation>
      </StringVectorProperty>
      <IntVectorProperty command="SetReconstructionBlend" default_values="8"
                         name="RBFReconstructionBlend" label="Reconstruction Blending"
                         number_of_elements="1">
        <EnumerationDomain name="enum">
          <Entry text="1 sample (no blending)" value="1" />
          <Entry text="4 samples" value="4" />
          <Entry text="8 samples" value="8" />
        </EnumerationDomain>
        <Documentation>
          Paper section 4.3: how many neighbouring cells' RBF sums are blended at a point
          (8 is continuous across faces, edges and corners; 1 is the fastest). Default 8, the
          fitter's: it measures its error with the same reconstruction.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty command="SetMaximumLevel" default_values="-1"
                         name="RBFMaximumLevel" label="Maximum Level" number_of_elements="1"
                         panel_visibility="advanced">
        <IntRangeDomain name="range" min="-1" max="30" />
        <Documentation>Deepest octree level evaluated (-1: all levels); coarser levels of detail.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty command="SetLevelOfDetail" default_values="0"
                         name="RBFLevelOfDetail" label="View-dependent LOD" number_of_elements="1"
                         panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>
          Paper section 4.2: evaluate coarser levels and take longer steps with distance
          along the ray.
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty command="SetLODDistance" default_values="0"
                            name="RBFLODDistance" label="LOD Distance" number_of_elements="1"
                            panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" />
        <Documentation>World distance along the ray after which one level is dropped and the step doubles (0: a quarter of the volume's diagonal).</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="RBFLevelOfDetail" value="1" />
        </Hints>
      </DoubleVectorProperty>
      <IntVectorProperty command="SetLODMaximumReduction" default_values="3"
                         name="RBFLODMaximumReduction" label="LOD Maximum Reduction"
                         number_of_elements="1" panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" max="20" />
        <Documentation>At most this many levels are dropped along a ray.</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility"
                                   property="RBFLevelOfDetail" value="1" />
        </Hints>
      </IntVectorProperty>
      <DoubleVectorProperty command="SetSampleDistance" default_values="-1"
                            name="RBFSampleDistance" label="Sample Distance"
                            number_of_elements="1" panel_visibility="advanced">
        <Documentation>
          Step along the rays in world units (as vtkVolumeMapper's SampleDistance); -1: half
          the smallest input spacing.
        </Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty command="SetAutoAdjustSampleDistances" default_values="1"
                         name="RBFAutoAdjustSampleDistances" label="Auto Adjust Sample Distances"
                         number_of_elements="1" panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>Trade step size and depth for frame rate during interaction.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty command="SetJittering" default_values="0"
                         name="RBFJittering" label="Jittering" number_of_elements="1"
                         panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>Jitter ray starts against wood-grain artefacts.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty command="SetExactEvaluation" default_values="0"
                         name="RBFExactEvaluation" label="Exact Evaluation"
                         number_of_elements="1" panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>Evaluate the RBF sum exactly (as the fitter and the sampler do) instead of the fast evaluation, which stays within 1e-4 of the data range per sample and 45 dB PSNR of the exact frame.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty command="SetSkipGridDepth" default_values="6"
                         name="RBFSkipGridDepth" label="Skip Grid Depth"
                         number_of_elements="1" panel_visibility="advanced">
        <IntRangeDomain name="range" min="1" max="8" />
        <Documentation>Finest depth of the empty-space skip grid (2^depth cells per axis): 6 takes 585 KiB, each step up 8x more memory and time to make it, at some frame time. Never changes the image.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty command="SetSkipGridBudget" default_values="0.075"
                            name="RBFSkipGridBudget" label="Skip Grid Budget"
                            number_of_elements="1" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>Share of the node bytes the skip grid may take: where the dense grid needs more, its finest depths keep only the 8-cell blocks that narrow their parents' bounds the most. 0 keeps the dense grid. Never changes the image; a smaller grid skips less empty space.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty command="SetCompactDeviceNodes" default_values="0"
                         name="RBFCompactDeviceNodes" label="Compact Device Nodes"
                         number_of_elements="1" panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>CUDA backend: render from the 12-byte compact nodes on the GPU (about 5x less device memory, 1.6-1.75x the kernel time) instead of the 32-byte nodes with their precomputed terms. The CPU backend always renders from compact nodes where the octree is on the compact lattice.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty command="SetShadingNormal" default_values="1"
                         name="RBFShadingNormal" label="Shading Normal"
                         number_of_elements="1" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry text="Analytic" value="0" />
          <Entry text="Central Difference" value="1" />
        </EnumerationDomain>
        <Documentation>
          The gradient that shades the volume (and that gradient opacity reads). Central
          Difference (default): central differences of the reconstructed function over one
          voxel of the input, as VTK's mappers compute them on the raw volume; shows the data
          without the fit's ripple. Analytic: the exact gradient of the RBF sum, faster, with
          a fine cross-hatch on surfaces.
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty command="SetPosition" default_values="0 0 0" name="Position"
                            number_of_elements="3" panel_visibility="never">
        <DoubleRangeDomain name="range" />
      </DoubleVectorProperty>
      <DoubleVectorProperty command="SetScale" default_values="1 1 1" name="Scale"
                            number_of_elements="3" panel_visibility="never">
        <DoubleRangeDomain name="range" />
      </DoubleVectorProperty>
      <DoubleVectorProperty command="SetOrientation" default_values="0 0 0" name="Orientation"
                            number_of_elements="3" panel_visibility="never">
        <DoubleRangeDomain name="range" />
      </DoubleVectorProperty>
      <DoubleVectorProperty command="SetOrigin" default_values="0 0 0" name="Origin"
                            number_of_elements="3" panel_visibility="never">
        <DoubleRangeDomain name="range" />
      </DoubleVectorProperty>
      <IntVectorProperty command="SetPickable" default_values="1" name="Pickable"
                         number_of_elements="1" panel_visibility="never">
        <BooleanDomain name="bool" />
      </IntVectorProperty>
      <!-- End of RBFVolumeRepresentation -->
    </RepresentationProxy>

    <Extension name="HyperTreeGridRepresentation">
      <Documentation>
        Adds "RBF Volume" to the representation menu of vtkHyperTreeGrid outputs (and of
        vtkPartitionedDataSet outputs of them, which ParaView shows with this proxy too).
      </Documentation>
      <RepresentationType subproxy="RBFVolumeRepresentation" text="RBF Volume" />
      <SubProxy>
        <Proxy name="RBFVolumeRepresentation" proxygroup="representations"
               proxyname="RBFVolumeRepresentation" />
        <ShareProperties subproxy="SurfaceRepresentation">
          <Exception name="Input" />
          <Exception name="Visibility" />
          <Exception name="Representation" />
        </ShareProperties>
        <ExposedProperties>
          <PropertyGroup label="RBF Volume Rendering">
            <Property name="ScalarOpacityFunction" />
            <Property name="ScalarOpacityUnitDistance" />
            <Property name="UseGradientOpacity" />
            <Property name="GradientOpacityFunction" />
            <Property name="Shade" />
            <Property name="BlendMode" />
            <Property name="IsosurfaceValues" />
            <Property name="RBFBackend" />
            <Property name="RBFBackendUsed" />
            <Property name="RBFReconstructionBlend" />
            <Property name="RBFMaximumLevel" />
            <Property name="RBFLevelOfDetail" />
            <Property name="RBFLODDistance" />
            <Property name="RBFLODMaximumReduction" />
            <Property name="RBFSampleDistance" />
            <Property name="RBFAutoAdjustSampleDistances" />
            <Property name="RBFJittering" />
            <Property name="RBFExactEvaluation" />
            <Property name="RBFShadingNormal" />
            <Property name="RBFSkipGridDepth" />
            <Property name="RBFSkipGridBudget" />
            <Property name="RBFCompactDeviceNodes" />
          </PropertyGroup>
        </ExposedProperties>
      </SubProxy>
    </Extension>
  </ProxyGroup>
</ServerManagerConfiguration>
