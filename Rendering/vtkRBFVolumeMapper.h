// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkRBFVolumeMapper
 * @brief   ray casts an RBF octree (Juba & Varshney 2007, section 4) on the CPU or the GPU
 *
 * vtkRBFVolumeMapper renders the reconstructed function of an RBF octree: the
 * vtkHyperTreeGrid produced by vtkRBFOctreeFitter or vtkRBFOctreeReader (in the layout of
 * vtkRBFOctreeConverter). It renders octrees and does not fit: a vtkImageData input is an
 * error that names the fitter; put vtkRBFOctreeFitter between the image and the mapper.
 * Use it with vtkVolume and vtkVolumeProperty as any volume mapper:
 *
 * - colour (RGB or gray) and scalar opacity transfer functions, scalar opacity unit distance;
 * - shading (ShadingNormal: central differences over a voxel by default, or the analytic
 *   gradient of the RBF sum) with the property's ambient, diffuse, specular and specular
 *   power (two-sided lighting, the renderer's first light);
 * - blend modes composite, maximum/minimum intensity and isosurface (the property's
 *   iso-surface values);
 * - cropping regions and clipping planes (vtkVolumeMapper API), opaque geometry in the
 *   renderer (rays stop at the z-buffer), perspective and parallel projection,
 *   ImageSampleDistance.
 *
 * Both backends run the same kernel (rbf::castRay, Core/include/rbf/RayCast.h); CPU is
 * OpenMP over image tiles, CUDA needs a build with RBF_ENABLE_CUDA and a usable device.
 *
 * Render() and RenderToImage() cast the frame the same way; Render() then draws the image
 * over the viewport with each texel centre on its ray's pixel centre (with one ray per
 * pixel every pixel shows its own ray, unresampled), RenderToImage() returns it without OpenGL, for batch use and tests.
 *
 * With BACKEND_AUTO on a machine without a usable CUDA device the CPU renders; that is said
 * once per process in the log (vtkLogger, INFO), not as a warning. BACKEND_CUDA without a
 * usable device is an error.
 *
 * @sa vtkGPUVolumeRayCastMapper vtkFixedPointVolumeRayCastMapper
 */
#ifndef vtkRBFVolumeMapper_h
#define vtkRBFVolumeMapper_h

#include "RBFVolumeRenderingModule.h" // for export macro
#include "vtkVolumeMapper.h"

#include <memory> // for std::unique_ptr
#include <string> // for std::string

class vtkImageData;
class vtkRenderer;
class vtkVolume;
class vtkCamera;

class RBFVOLUMERENDERING_EXPORT vtkRBFVolumeMapper : public vtkVolumeMapper
{
public:
  static vtkRBFVolumeMapper* New();
  vtkTypeMacro(vtkRBFVolumeMapper, vtkVolumeMapper);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum BackendType
  {
    BACKEND_AUTO = 0,
    BACKEND_CPU = 1,
    BACKEND_CUDA = 2
  };

  ///@{
  /**
   * Where the rays are cast. AUTO picks CUDA when the build has it and a device is usable,
   * else CPU. Initial value is BACKEND_AUTO.
   */
  vtkSetClampMacro(Backend, int, BACKEND_AUTO, BACKEND_CUDA);
  vtkGetMacro(Backend, int);
  void SetBackendToAuto() { this->SetBackend(BACKEND_AUTO); }
  void SetBackendToCPU() { this->SetBackend(BACKEND_CPU); }
  void SetBackendToCUDA() { this->SetBackend(BACKEND_CUDA); }
  ///@}

  /**
   * The backend that rendered the last frame (BACKEND_CPU or BACKEND_CUDA), or -1 before
   * the first frame or after a failed one.
   */
  vtkGetMacro(LastUsedBackend, int);

  ///@{
  /**
   * Number of samples blended per depth of the octree (paper section 4.3): 1 (fastest,
   * seams at cell faces), 4 or 8 (C1-continuous). Any other value is an error and leaves
   * the setting unchanged. Initial value is 8 (rbf::kDefaultBlend, as for the fitter and
   * the sampler: the fitter measures its error with this reconstruction).
   */
  virtual void SetBlend(int);
  vtkGetMacro(Blend, int);
  ///@}

  ///@{
  /**
   * Deepest octree depth evaluated (0 = root only). Negative means all levels.
   * Initial value is -1.
   */
  vtkSetMacro(MaximumLevel, int);
  vtkGetMacro(MaximumLevel, int);
  ///@}

  ///@{
  /**
   * View-dependent level of detail (paper section 4.2): every LODDistance world units
   * travelled inside the volume, the maximum depth drops by one level and the step doubles
   * (at most LODMaximumReduction times). Initial values: off, distance 0 (one quarter of
   * the volume diagonal when 0), reduction 3.
   */
  vtkSetMacro(LOD, vtkTypeBool);
  vtkGetMacro(LOD, vtkTypeBool);
  vtkBooleanMacro(LOD, vtkTypeBool);
  vtkSetClampMacro(LODDistance, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(LODDistance, double);
  vtkSetClampMacro(LODMaximumReduction, int, 0, 20);
  vtkGetMacro(LODMaximumReduction, int);
  ///@}

  ///@{
  /**
   * Interactive level of detail: when the render window asks for at least
   * InteractiveUpdateRate frames per second (VTK's interactive renders), the mapper scales
   * sample distance and image sample distance and drops octree levels so the frame fits the
   * volume's allocated render time, and renders at full quality when interaction stops.
   * Needs AutoAdjustSampleDistances. Initial values: rate 1.0, maximum scale 4.
   */
  vtkSetClampMacro(InteractiveUpdateRate, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(InteractiveUpdateRate, double);
  vtkSetClampMacro(MaximumInteractiveScale, double, 1.0, 64.0);
  vtkGetMacro(MaximumInteractiveScale, double);
  ///@}

  ///@{
  /**
   * Distance between samples along a ray in world units. A value <= 0 uses half the
   * smallest input spacing. Initial value is -1.
   */
  vtkSetMacro(SampleDistance, double);
  vtkGetMacro(SampleDistance, double);
  ///@}

  ///@{
  /**
   * Allow the mapper to coarsen the sampling during interaction (see InteractiveUpdateRate).
   * Initial value is 1 (on).
   */
  vtkSetClampMacro(AutoAdjustSampleDistances, vtkTypeBool, 0, 1);
  vtkGetMacro(AutoAdjustSampleDistances, vtkTypeBool);
  vtkBooleanMacro(AutoAdjustSampleDistances, vtkTypeBool);
  ///@}

  ///@{
  /**
   * Screen pixels per ray along each axis (1 = one ray per pixel; 2 = a quarter of the rays,
   * the image is magnified). Initial value is 1.0.
   */
  vtkSetClampMacro(ImageSampleDistance, double, 0.1, 100.0);
  vtkGetMacro(ImageSampleDistance, double);
  ///@}

  ///@{
  /**
   * Offset every ray's samples by a per-pixel pseudo-random fraction of a step (against
   * wood-grain artefacts). Initial value is 0 (off).
   */
  vtkSetClampMacro(UseJittering, vtkTypeBool, 0, 1);
  vtkGetMacro(UseJittering, vtkTypeBool);
  vtkBooleanMacro(UseJittering, vtkTypeBool);
  ///@}

  ///@{
  /**
   * Composite rays stop when their opacity reaches this. With 0.998 the rest of the ray
   * changes a channel by less than 1/255. Values > 1 disable early termination.
   * Initial value is 0.998.
   */
  vtkSetClampMacro(EarlyTerminationThreshold, double, 0.0, 2.0);
  vtkGetMacro(EarlyTerminationThreshold, double);
  ///@}

  ///@{
  /**
   * Skip octree cells whose conservative value range the transfer function maps to zero
   * opacity (never changes the image; off only for testing). Initial value is 1 (on).
   */
  vtkSetClampMacro(EmptySpaceSkipping, vtkTypeBool, 0, 1);
  vtkGetMacro(EmptySpaceSkipping, vtkTypeBool);
  vtkBooleanMacro(EmptySpaceSkipping, vtkTypeBool);
  ///@}

  ///@{
  /**
   * Skip empty space with the skip grid too: 64^3 (and coarser, for reduced levels of
   * detail) conservative bounds of the reconstructed function (rbf::computeSkipGrid,
   * 585 KiB, made once per input), finer than the node cells where the octree stops
   * early, e.g. the air next to a surface inside a coarse leaf. Never changes the image;
   * off only to measure it (the grid is made either way). Initial value is 1 (on).
   */
  vtkSetClampMacro(UseSkipGrid, vtkTypeBool, 0, 1);
  vtkGetMacro(UseSkipGrid, vtkTypeBool);
  vtkBooleanMacro(UseSkipGrid, vtkTypeBool);
  ///@}

  ///@{
  /**
   * Evaluate the reconstructed function exactly (the evaluator the fitter measured its
   * error with and vtkRBFOctreeSampler uses) instead of the CPU backend's fast evaluation
   * (truncated Gaussian support and a cheaper exponential: within 1e-4 of the data range
   * per sample, and frames within 45 dB PSNR and 8/255 per channel of the exact frame;
   * Docs/Rendering.md, "Error budget"). Initial value is 0 (off: fast).
   */
  vtkSetClampMacro(ExactEvaluation, vtkTypeBool, 0, 1);
  vtkGetMacro(ExactEvaluation, vtkTypeBool);
  vtkBooleanMacro(ExactEvaluation, vtkTypeBool);
  ///@}

  ///@{
  /**
   * The skip grid's finest depth, 1..8: 2^depth cells per axis (never finer than 2 samples
   * of the octree's finest level per cell). Each step down keeps 8x fewer cells, so it is
   * made about 8x faster and takes 8x less memory (7: 4.6 MiB, 6: 585 KiB, 5: 73 KiB), at
   * some frame time where coarse leaves border visible matter (Docs/Rendering.md, "Skip
   * grid depth and code width"). Never changes the image. Changing it remakes the grid before the next
   * frame. An input that carries a grid of this depth for its own nodes (field data
   * RBFSkipGrid: vtkRBFOctreeFitter's, a .rbf file's skip-grid section) is used as it is.
   * Initial value is 6.
   */
  vtkSetClampMacro(SkipGridDepth, int, 1, 8);
  vtkGetMacro(SkipGridDepth, int);
  ///@}

  ///@{
  /**
   * The most memory the skip grid may take, as a share of the node bytes the mapper holds
   * (12 a node in compact form, 32 otherwise; rbf::sparsifySkipGrid). A grid larger than
   * that keeps its coarse depths dense and, at its one to three finest depths, only the
   * 8-cell blocks that narrow their parents' bounds the most; 0 keeps the dense grid
   * whatever it takes. Never changes the image. Changing it remakes the grid before the
   * next frame. Initial value is 0.075 (rbf::preferredSkipGridBudget: with the child-rank
   * index, under 10 % of the compact node bytes at 1.03-1.08x the dense grid's CPU frame
   * time; Docs/Rendering.md, "Sparse skip grid").
   */
  vtkSetClampMacro(SkipGridBudget, double, 0.0, 1.0);
  vtkGetMacro(SkipGridBudget, double);
  ///@}

  ///@{
  /**
   * Node form of the CUDA backend's frames for an octree on the compact lattice (every
   * default fit, every version-2 file). Off: the device holds the 32-byte nodes with their
   * precomputed terms and per-node tail bounds (about 68 bytes a node; the host keeps the
   * 32-byte nodes for the upload), the fastest frames. On: the device renders from the
   * 12-byte compact nodes as the CPU backend always does (about 12.5 bytes a node with the
   * child-rank index and tail bounds: 5x less device memory), decoding each term, at
   * 1.6-1.75x the kernel time (Docs/CUDA.md, "Node form on the device"). Never changes the image
   * beyond float rounding. Octrees off the lattice use 32-byte nodes either way. Initial
   * value is off.
   */
  vtkSetMacro(CompactDeviceNodes, vtkTypeBool);
  vtkGetMacro(CompactDeviceNodes, vtkTypeBool);
  vtkBooleanMacro(CompactDeviceNodes, vtkTypeBool);
  ///@}

  enum ShadingNormalType
  {
    NORMAL_ANALYTIC = 0,
    NORMAL_CENTRAL_DIFFERENCE = 1
  };

  ///@{
  /**
   * The gradient that shades samples (and that gradient opacity reads). CENTRAL_DIFFERENCE:
   * central differences of the reconstructed function over one voxel of the input on each
   * axis, the operator VTK's own mappers apply to the raw volume's voxels; it shows the data
   * without the fit's ripple between samples. ANALYTIC: the exact gradient of the RBF sum,
   * faster (one evaluation with the value instead of six more), with a fine cross-hatch on
   * surfaces (Docs/Rendering.md, "Shading normals"). Lighting follows VTK's mappers: the
   * property's coefficients weighted by the light's colours and intensity (VTK's default
   * light has a black ambient colour). Initial value is NORMAL_CENTRAL_DIFFERENCE.
   */
  vtkSetClampMacro(ShadingNormal, int, NORMAL_ANALYTIC, NORMAL_CENTRAL_DIFFERENCE);
  vtkGetMacro(ShadingNormal, int);
  void SetShadingNormalToAnalytic() { this->SetShadingNormal(NORMAL_ANALYTIC); }
  void SetShadingNormalToCentralDifference() { this->SetShadingNormal(NORMAL_CENTRAL_DIFFERENCE); }
  const char* GetShadingNormalAsString();
  ///@}

  /**
   * Render the volume as seen from ren's active camera (and lit by its first light, or a
   * headlight) into image, width x height pixels, without OpenGL and without a render
   * window. image gets 4 unsigned-char components (RGBA, colour premultiplied by alpha, i.e.
   * composited over black) in point data "RGBA" and a float "Depth" array (world distance
   * from the near plane of the first contributing sample, -1 where none). Ignores
   * ImageSampleDistance, the z-buffer and interactive LOD. Returns false (with an error)
   * when it cannot render.
   */
  bool RenderToImage(vtkRenderer* ren, vtkVolume* vol, int width, int height, vtkImageData* image);

  ///@{
  /**
   * A folder where every frame is also written as an rbf::SceneRecord (the octree, the
   * parameters and the image), named <program>[-<first argument>]-<pid>-<n>.rbfscene, so
   * it can be replayed without VTK (Testing/GPU/TestCudaReplay.cxx replays records with
   * CUDA; Docs/SceneReplay.md). nullptr or empty records nothing. Initial value is nullptr.
   */
  vtkSetStringMacro(SceneRecordDirectory);
  vtkGetStringMacro(SceneRecordDirectory);
  ///@}

  /// Seconds of the last frame's ray casting (without display).
  vtkGetMacro(LastRenderTime, double);

  /// Bytes the mapper keeps for the volume on the host: the octree nodes (the compact 12-byte
  /// nodes with their child-rank index where the octree lies on the compact lattice, as every
  /// default fit and version-2 file does; else 32 bytes a node), the skip grid and, once a
  /// frame may use them, the tail bounds (4 bytes per node, or per subdivided node in compact
  /// form; made only for the CUDA backend (Auto with a usable device, or CUDA) and for
  /// octrees deeper than the CPU's descent cache, 12 levels: the CPU's cached evaluation has
  /// no use for them).
  vtkIdType GetVolumeMemorySize();

  /**
   * Render-time memory on the host, in bytes, as of now (read it after a render): the
   * octree's nodes and acceleration structures (GetVolumeMemorySize()) plus the per-frame
   * image and depth buffers the mapper keeps between frames (rbf::renderMemory; `rbf info`
   * prints the octree's share). 0 before the input was first read.
   */
  vtkIdType GetHostMemoryBytes();

  /**
   * Render-time memory on the GPU, in bytes, as of now (read it after a render): the device
   * copy of the octree (nodes, node constants, tail bounds, skip grid) and the CUDA frame
   * buffers this mapper holds (rbf::CudaRenderContext::deviceBytes). 0 without CUDA, before
   * the first CUDA frame and after ReleaseGraphicsResources.
   */
  vtkIdType GetDeviceMemoryBytes();

  ///@{
  /// vtkAbstractVolumeMapper API.
  void Render(vtkRenderer* ren, vtkVolume* vol) override;
  void ReleaseGraphicsResources(vtkWindow*) override;
  double* GetBounds() override;
  void GetBounds(double bounds[6]) override { this->vtkVolumeMapper::GetBounds(bounds); }
  ///@}

protected:
  vtkRBFVolumeMapper();
  ~vtkRBFVolumeMapper() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;

  int Backend;
  int LastUsedBackend;
  int Blend;
  int MaximumLevel;
  vtkTypeBool LOD;
  double LODDistance;
  int LODMaximumReduction;
  double InteractiveUpdateRate;
  double MaximumInteractiveScale;
  double SampleDistance;
  vtkTypeBool AutoAdjustSampleDistances;
  double ImageSampleDistance;
  vtkTypeBool UseJittering;
  double EarlyTerminationThreshold;
  vtkTypeBool EmptySpaceSkipping;
  vtkTypeBool UseSkipGrid;
  vtkTypeBool ExactEvaluation;
  int SkipGridDepth;
  double SkipGridBudget;
  vtkTypeBool CompactDeviceNodes;
  int ShadingNormal;
  double LastRenderTime;
  char* SceneRecordDirectory;

private:
  vtkRBFVolumeMapper(const vtkRBFVolumeMapper&) = delete;
  void operator=(const vtkRBFVolumeMapper&) = delete;

  struct Internals;
  std::unique_ptr<Internals> Internal;
  bool UpdateOctree(std::string* err);
  // The interactive coarsening of this frame (1 = full quality), from the last frame's time.
  double UpdateInteractiveScale(vtkRenderer* ren, vtkVolume* vol);
  // The one frame path of Render and RenderToImage: width x height rays of ren's active
  // camera, into rgba (premultiplied RGBA8) and depth (may be null); with useZBuffer the
  // rays stop at the window's z-buffer.
  bool RenderFrame(vtkRenderer* ren, vtkVolume* vol, int width, int height, double aspect,
    double scale, bool useZBuffer, unsigned char* rgba, float* depth);
};

#endif
