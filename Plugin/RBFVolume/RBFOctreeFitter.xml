<ServerManagerConfiguration>
  <ProxyGroup name="filters">
    <SourceProxy name="RBFOctreeFit" class="vtkRBFOctreeFitter" label="RBF Octree Fit">
      <Documentation short_help="Fit a volume with an octree of Gaussian RBFs."
                     long_help="Fits a scalar volume with a multiresolution octree of anisotropic Gaussian RBFs (Juba and Varshney 2007).">
        Fits the chosen point array of an image (vtkImageData) with one axis-aligned
        anisotropic Gaussian per octree node, level by level on a box-downsampled pyramid,
        subdividing the nodes whose error is above the threshold down to the full
        resolution. The output is the octree as a vtkHyperTreeGrid (one cell per RBF, cell
        arrays w0, w1, Centre, Sigma, Minimum, Maximum, Depth); its field data (Information
        panel) holds the RBF count, levels, RMS and maximum error (% of the value range) and
        bytes. Show it with the "RBF Volume" representation, save it with File > Save Data
        (.rbf). Progress is shown in the progress bar; Abort stops the fit (no output).
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <ProxyGroupDomain name="groups">
          <Group name="sources" />
          <Group name="filters" />
        </ProxyGroupDomain>
        <DataTypeDomain name="input_type">
          <DataType value="vtkImageData" />
        </DataTypeDomain>
        <InputArrayDomain name="input_array" attribute_type="point" />
        <Documentation>The volume to fit.</Documentation>
      </InputProperty>
      <StringVectorProperty name="SelectInputScalars" label="Scalars"
                            command="SetInputArrayToProcess" number_of_elements="5"
                            element_types="0 0 0 0 2" animateable="0">
        <ArrayListDomain name="array_list" attribute_type="Scalars" input_domain_name="input_array">
          <RequiredProperties>
            <Property name="Input" function="Input" />
          </RequiredProperties>
        </ArrayListDomain>
        <Documentation>The point array to fit.</Documentation>
      </StringVectorProperty>
      <IntVectorProperty name="Component" command="SetComponent" default_values="0"
                         number_of_elements="1" panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" />
        <Documentation>Component of the array to fit (for arrays of several components).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="ThresholdMode" command="SetThresholdMode" default_values="1"
                         number_of_elements="1">
        <EnumerationDomain name="enum">
          <Entry text="Node RMS" value="0" />
          <Entry text="Global RMS" value="1" />
          <Entry text="Max Error" value="2" />
        </EnumerationDomain>
        <Documentation>
          What the threshold bounds (default Global RMS, as rbf fit). Global RMS: the RMS over
          the whole volume comes out at or under the threshold, with as few RBFs as found.
          Node RMS (the paper): a node is subdivided while the RMS error over its cell is
          above the threshold. Max Error: the largest error anywhere comes out at or under
          the threshold.
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="Threshold" command="SetThreshold" default_values="0.02"
                            number_of_elements="1">
        <DoubleRangeDomain name="range" min="0.0001" max="1" />
        <Documentation>Error threshold as a fraction of the input's value range (0.02 = 2 %).</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="MaximumLevels" command="SetMaximumLevels" default_values="0"
                         number_of_elements="1">
        <IntRangeDomain name="range" min="0" max="24" />
        <Documentation>Levels of the octree at most (1 = the root only); 0 refines down to the full resolution.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="SkipGridDepth" command="SetSkipGridDepth" default_values="6"
                         number_of_elements="1" panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" max="8" />
        <Documentation>Finest depth of the renderers' skip grid, made at the end of the fit and carried with the octree (field data RBFSkipGrid, the .rbf file's skip-grid section) so that the RBF volume representation loads it instead of making it; 0 makes none. Default 6, the representation's default.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="RefitIterations" command="SetRefitIterations" default_values="0"
                         number_of_elements="1">
        <IntRangeDomain name="range" min="0" max="10000" />
        <Documentation>Conjugate-gradient iterations of the joint least-squares refit of all weights after each fit's structure is fixed (0 = off). With the global RMS threshold the target is met with fewer RBFs (Docs/Fitting.md, "Joint refit"); about 10 iterations take most of the gain. Needs blend 1 or 8; a distributed fit over several processes runs without it.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="WidthMethod" command="SetWidthMethod" default_values="0"
                         number_of_elements="1" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry text="MLE" value="0" />
          <Entry text="Iterative (anisotropic)" value="1" />
          <Entry text="Iterative (isotropic)" value="2" />
        </EnumerationDomain>
        <Documentation>
          How each Gaussian's widths are chosen: maximum-likelihood estimate from the
          residual (paper eq. 4, fast), or the paper's greedy iterative growth, anisotropic
          ('balloon') or isotropic (section 3.2-3.3, slower; for comparison, Table 1).
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="Blend" command="SetBlend" default_values="8"
                         number_of_elements="1" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry text="1 sample" value="1" />
          <Entry text="4 samples" value="4" />
          <Entry text="8 samples" value="8" />
        </EnumerationDomain>
        <Documentation>
          The reconstruction the error is measured with (the renderer's blending, paper
          section 4.3); render with the same for the stated error.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="ConstantMode" command="SetConstantMode" default_values="0"
                         number_of_elements="1" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry text="Zero" value="0" />
          <Entry text="Minimum" value="1" />
          <Entry text="Mean" value="2" />
        </EnumerationDomain>
        <Documentation>Initial constant term of the root (zero as in the paper, or the input's minimum or mean).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="NodeEncoding" command="SetNodeEncoding" default_values="1"
                         number_of_elements="1" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry text="32-byte (paper)" value="0" />
          <Entry text="Compact (12 bytes)" value="1" />
        </EnumerationDomain>
        <Documentation>
          The node values the fit produces: Compact puts them on the 12-byte nodes' lattice
          (.rbf version 2, the reported errors are the stored function's); 32-byte keeps float
          values (the paper's node, .rbf version 1). In memory both are 32-byte nodes.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="NumberOfThreads" command="SetNumberOfThreads" default_values="0"
                         number_of_elements="1" panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" max="256" />
        <Documentation>OpenMP threads (0: all cores). The result does not depend on it.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="MemoryMode" command="SetMemoryMode" default_values="0"
                         number_of_elements="1" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Auto" />
          <Entry value="1" text="Reconstruction (fastest)" />
          <Entry value="2" text="Low (near the input's size)" />
        </EnumerationDomain>
        <Documentation>Peak memory against time of the error passes. The octree is the same in every mode. Auto: Low for 8/16-bit volumes of 2^26 samples or more.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="PieceGhostWidth" command="SetPieceGhostWidth" default_values="8"
                         number_of_elements="1" panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" max="1024" />
        <Documentation>
          In parallel (each rank fits its piece of the image): samples fitted beyond every
          face shared with another piece, so that the nodes next to the face are fitted on
          data from both sides and the two pieces agree there. Default 8 (the finest two
          levels' fit blocks); the pipeline's ghost levels are used when larger.
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="ReferenceRange" command="SetReferenceRange"
                            default_values="0 0" number_of_elements="2"
                            panel_visibility="advanced">
        <Documentation>
          The value range the threshold is a fraction of. 0 0 (default): the input's range;
          in parallel the range of the whole input, reduced over the ranks, so that every
          piece fits to the same absolute target.
        </Documentation>
      </DoubleVectorProperty>
      <Hints>
        <ShowInMenu category="RBF Volume" />
      </Hints>
    </SourceProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
